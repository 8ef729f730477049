// tests/cpp/check.hpp: a minimal check harness (no framework dependency).
// Each CHECK* records a failure with file:line and the values involved and lets the
// test continue; RAC_TEST_MAIN_RETURN() ends main with a nonzero code on any failure.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

namespace rac_test {

inline int& failures() {
  static int n = 0;
  return n;
}
inline int& checks() {
  static int n = 0;
  return n;
}

inline void fail(const char* file, int line, const char* expr, const std::string& detail) {
  ++failures();
  std::fprintf(stderr, "%s:%d: CHECK FAILED: %s%s%s\n", file, line, expr, detail.empty() ? "" : "  -- ",
               detail.c_str());
}

inline std::string fmt(const char* f, double a, double b, double c = 0.0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

/// Return code of main: 0 when every check passed; prints a one-line summary.
inline int finish(const char* name) {
  std::printf("%s: %d checks, %d failures\n", name, checks(), failures());
  return failures() == 0 ? 0 : 1;
}

}  // namespace rac_test

/// Boolean condition.
#define CHECK(cond)                                                       \
  do {                                                                    \
    ++rac_test::checks();                                                 \
    if (!(cond)) rac_test::fail(__FILE__, __LINE__, #cond, std::string()); \
  } while (0)

/// Boolean condition with a printf-style message of up to three doubles.
#define CHECK_MSG(cond, f, ...)                                                          \
  do {                                                                                   \
    ++rac_test::checks();                                                                \
    if (!(cond)) rac_test::fail(__FILE__, __LINE__, #cond, rac_test::fmt(f, __VA_ARGS__)); \
  } while (0)

/// |a - b| <= tol (absolute); NaN fails.
#define CHECK_NEAR(a, b, tol)                                                                        \
  do {                                                                                               \
    ++rac_test::checks();                                                                            \
    const double ca_ = static_cast<double>(a), cb_ = static_cast<double>(b), ct_ = (tol);            \
    if (!(std::abs(ca_ - cb_) <= ct_))                                                               \
      rac_test::fail(__FILE__, __LINE__, #a " ~= " #b,                                               \
                     rac_test::fmt("%.17g vs %.17g (tol %.3g)", ca_, cb_, ct_));                     \
  } while (0)

/// a <= b; NaN fails.
#define CHECK_LE(a, b)                                                                              \
  do {                                                                                              \
    ++rac_test::checks();                                                                           \
    const double ca_ = static_cast<double>(a), cb_ = static_cast<double>(b);                        \
    if (!(ca_ <= cb_)) rac_test::fail(__FILE__, __LINE__, #a " <= " #b, rac_test::fmt("%.17g vs %.17g", ca_, cb_)); \
  } while (0)

/// a < b; NaN fails.
#define CHECK_LT(a, b)                                                                              \
  do {                                                                                              \
    ++rac_test::checks();                                                                           \
    const double ca_ = static_cast<double>(a), cb_ = static_cast<double>(b);                        \
    if (!(ca_ < cb_)) rac_test::fail(__FILE__, __LINE__, #a " < " #b, rac_test::fmt("%.17g vs %.17g", ca_, cb_)); \
  } while (0)

/// a == b as integers (counts, status words).
#define CHECK_EQ_INT(a, b)                                                                          \
  do {                                                                                              \
    ++rac_test::checks();                                                                           \
    const long long ca_ = static_cast<long long>(a), cb_ = static_cast<long long>(b);               \
    if (!(ca_ == cb_))                                                                              \
      rac_test::fail(__FILE__, __LINE__, #a " == " #b,                                              \
                     rac_test::fmt("%.0f vs %.0f", static_cast<double>(ca_), static_cast<double>(cb_))); \
  } while (0)

/// The expression throws std::invalid_argument whose what() contains `needle`.
#define CHECK_THROWS_WITH(expr, needle)                                                              \
  do {                                                                                               \
    ++rac_test::checks();                                                                            \
    bool thrown_ = false;                                                                            \
    try {                                                                                            \
      (void)(expr);                                                                                  \
    } catch (const std::invalid_argument& ex_) {                                                     \
      thrown_ = true;                                                                                \
      if (std::strstr(ex_.what(), (needle)) == nullptr)                                              \
        rac_test::fail(__FILE__, __LINE__, #expr " message names " #needle, ex_.what());             \
    } catch (...) {                                                                                  \
      thrown_ = true;                                                                                \
      rac_test::fail(__FILE__, __LINE__, #expr, "threw something other than std::invalid_argument"); \
    }                                                                                                \
    if (!thrown_) rac_test::fail(__FILE__, __LINE__, #expr, "did not throw std::invalid_argument");  \
  } while (0)
