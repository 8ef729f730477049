// urdf_to_json: the ChainDescription that rac's C++ URDF loader (rac/chain/urdf_loader.hpp,
// component rac::urdf) reads from a URDF, printed as JSON, so that
// tests/python/test_urdf_cpp.py can compare it with the Python loader (rac.urdf).
//   urdf_to_json FILE BASE_LINK TIP_LINK [JOINT=VALUE ...] [--gravity GX GY GZ]
// Exit 0 and JSON on stdout; exit 2 and "error: <message>" on stderr on a rejected input.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "rac/chain/chain.hpp"
#include "rac/chain/urdf_loader.hpp"

namespace {

std::string num(double x) {
  if (std::isinf(x)) return x > 0 ? "Infinity" : "-Infinity";
  if (std::isnan(x)) return "NaN";
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

std::string str(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}

template <typename V>
std::string arr(const V& v) {
  std::string o = "[";
  for (int i = 0; i < v.size(); ++i) o += (i ? ", " : "") + num(v[i]);
  return o + "]";
}

std::string transform(const rac::Transform& T) {
  std::string o = "[";
  for (int i = 0; i < 4; ++i) {
    o += i ? ", [" : "[";
    for (int j = 0; j < 4; ++j) o += (j ? ", " : "") + num(i < 3 ? (j < 3 ? T.R(i, j) : T.p[i]) : (j < 3 ? 0.0 : 1.0));
    o += "]";
  }
  return o + "]";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::cerr << "usage: urdf_to_json FILE BASE_LINK TIP_LINK [JOINT=VALUE ...] [--gravity GX GY GZ]\n";
    return 1;
  }
  std::map<std::string, double> locked;
  Eigen::Vector3d g(0.0, 0.0, -9.81);
  for (int i = 4; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--gravity" && i + 3 < argc) {
      g = Eigen::Vector3d(std::atof(argv[i + 1]), std::atof(argv[i + 2]), std::atof(argv[i + 3]));
      i += 3;
    } else if (a.find('=') != std::string::npos) {
      locked[a.substr(0, a.find('='))] = std::atof(a.substr(a.find('=') + 1).c_str());
    } else {
      std::cerr << "unknown argument " << a << "\n";
      return 1;
    }
  }
  std::vector<std::string> notes;
  rac::ChainDescription d;
  try {
    d = rac::chain_from_urdf_file(argv[1], argv[2], argv[3], locked, g, &notes);
    if (d.joints.size() == 7) rac::SerialChain<7>{d};  // the core accepts it (validation)
    if (d.joints.size() == 6) rac::SerialChain<6>{d};
    if (d.joints.size() == 2) rac::SerialChain<2>{d};
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  std::cout << "{\"name\": " << str(d.name) << ", \"base_link\": " << str(d.base_link) << ", \"tip_link\": "
            << str(d.tip_link) << ",\n \"tip\": " << transform(d.tip) << ", \"gravity\": " << arr(d.gravity)
            << ",\n \"notes\": [";
  for (std::size_t i = 0; i < notes.size(); ++i) std::cout << (i ? ", " : "") << str(notes[i]);
  std::cout << "],\n \"joints\": [";
  for (std::size_t i = 0; i < d.joints.size(); ++i) {
    const auto& j = d.joints[i];
    std::cout << (i ? ",\n  " : "\n  ") << "{\"name\": " << str(j.name) << ", \"link\": " << str(j.link)
              << ", \"type\": " << str(j.type == rac::JointType::revolute ? "revolute" : "prismatic")
              << ", \"placement\": " << transform(j.placement) << ", \"axis\": " << arr(j.axis)
              << ", \"inertia\": " << arr(j.inertia) << ", \"lower\": " << num(j.lower) << ", \"upper\": "
              << num(j.upper) << ", \"velocity\": " << num(j.velocity) << ", \"effort\": " << num(j.effort)
              << ", \"damping\": " << num(j.damping) << ", \"friction\": " << num(j.friction) << "}";
  }
  std::cout << "]}\n";
  return 0;
}
