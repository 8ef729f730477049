// python/src/support.hpp: the value conversions of values.hpp plus the batch runner:
// watch() runs C++ work with the GIL released, checks for signals (Ctrl-C) and calls the
// progress callback every 20 ms, and re-raises what went wrong (the run named) once the
// work has stopped.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <new>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "rac/batch.hpp"
#include "values.hpp"

namespace racpy {

/// Raise the Python exception for a failed run of a batch, the run named:
/// std::invalid_argument -> ValueError, std::bad_alloc / std::length_error -> MemoryError.
[[noreturn]] inline void raise_batch_error(const rac::BatchError& e, const std::string& label) {
  const std::string where = label + " " + e.what();
  try {
    std::rethrow_exception(e.cause());
  } catch (const std::invalid_argument&) {
    raise(PyExc_ValueError, where);
  } catch (const std::bad_alloc&) {
    raise(PyExc_MemoryError, where + " (cannot allocate the run's memory)");
  } catch (const std::length_error&) {
    raise(PyExc_MemoryError, where);
  } catch (...) {
    raise(PyExc_RuntimeError, where);
  }
}

/// Run work(stop, done) on a std::thread while this thread (holding the GIL on entry)
/// waits with the GIL released; every 20 ms it takes the GIL to check for signals
/// (Ctrl-C: KeyboardInterrupt) and to call progress(n newly done) when given. A Python
/// exception from either sets `stop` (the work ends at its next check) and is
/// re-raised once the work has ended; a rac::BatchError from the work is re-raised as
/// the Python exception of its cause, naming the run (`label` prefixes it).
template <typename Work>
void watch(Work&& work, std::size_t n, const py::object& progress, const std::string& label) {
  std::atomic<bool> stop{false};
  std::atomic<std::size_t> done{0};
  std::mutex mu;
  std::condition_variable cv;
  bool finished = false;
  std::exception_ptr err;
  std::optional<py::error_already_set> pyerr;
  {
    py::gil_scoped_release release;
    std::thread runner([&] {
      try {
        work(stop, done);
      } catch (...) {
        err = std::current_exception();
      }
      {
        std::lock_guard<std::mutex> lock(mu);
        finished = true;
      }
      cv.notify_all();
    });
    std::size_t reported = 0;
    for (;;) {
      bool fin;
      {
        std::unique_lock<std::mutex> lock(mu);
        fin = cv.wait_for(lock, std::chrono::milliseconds(20), [&] { return finished; });
      }
      if (!pyerr) {
        py::gil_scoped_acquire acquire;
        try {
          if (PyErr_CheckSignals() != 0) throw py::error_already_set();
          const std::size_t d = std::min(done.load(), n);
          if (!progress.is_none() && d != reported) {
            progress(d - reported);
            reported = d;
          }
        } catch (py::error_already_set& e) {
          pyerr.emplace(std::move(e));
          stop.store(true);
        }
      }
      if (fin) break;
    }
    runner.join();
  }
  if (pyerr) throw std::move(*pyerr);
  if (err) {
    try {
      std::rethrow_exception(err);
    } catch (const rac::BatchError& e) {
      raise_batch_error(e, label);
    }
  }
}

/// The scenarios argument of a batch: a sequence of Scenario, each named on error.
template <typename S>
std::vector<S> to_objects(const py::handle& seq, const std::string& name) {
  if (PyUnicode_Check(seq.ptr()) || !PySequence_Check(seq.ptr()))
    raise(PyExc_TypeError, name + " must be a sequence of " + std::string(py::str(py::type::of<S>().attr("__name__"))) +
                               "; got " + describe(seq));
  std::vector<S> out;
  py::sequence s = py::reinterpret_borrow<py::sequence>(seq);
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) out.push_back(to_object<S>(s[i], name + "[" + std::to_string(i) + "]"));
  return out;
}

/// A numpy column of get(row) for each row of a batch's results (T: the column's dtype).
template <typename T, typename Row, typename Get>
py::array column(const std::vector<Row>& rows, Get&& get) {
  py::array_t<T> a(static_cast<py::ssize_t>(rows.size()));
  T* p = a.mutable_data();
  for (std::size_t i = 0; i < rows.size(); ++i) p[i] = get(rows[i]);
  return a;
}

}  // namespace racpy
