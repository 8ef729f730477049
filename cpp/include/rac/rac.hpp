// rac/rac.hpp: everything, in reading order (model -> controller -> plant -> simulation).
#pragma once

#include "rac/types.hpp"
#include "rac/arm_parameters.hpp"
#include "rac/kinematics.hpp"
#include "rac/dynamics.hpp"
#include "rac/regressor.hpp"
#include "rac/unstructured.hpp"
#include "rac/path.hpp"
#include "rac/controller.hpp"
#include "rac/plant.hpp"
#include "rac/simulation.hpp"
#include "rac/scenarios.hpp"
