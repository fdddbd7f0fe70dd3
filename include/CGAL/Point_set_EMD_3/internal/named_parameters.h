// SPDX-License-Identifier: GPL-3.0-or-later
//
// Reading the named parameters shared by the package's functions.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_NAMED_PARAMETERS_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_NAMED_PARAMETERS_H

#include <CGAL/Point_set_EMD_3/exceptions.h>
#include <CGAL/Point_set_EMD_3/internal/point_cloud.h>

#include <CGAL/Named_function_parameters.h>

#include <cmath>
#include <functional>
#include <sstream>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// Checks a user-given positive scalar parameter.
inline void check_positive_parameter(double value, const char* name)
{
  if (!(std::isfinite(value) && value > 0)) {
    std::ostringstream os;
    os << "parameter " << name << " = " << value << " must be finite and positive";
    throw Invalid_input(os.str());
  }
}

/// A positive scalar parameter whose default derives from the data: 0 when the
/// caller did not give it, otherwise its value, checked (throws `Invalid_input`).
template <typename TagType, typename NamedParameters>
double optional_positive_parameter(const NamedParameters& np, TagType tag, const char* name)
{
  if constexpr (CGAL::parameters::is_default_parameter<NamedParameters, TagType>::value) {
    (void)np;
    (void)tag;
    (void)name;
    return 0.0;
  } else {
    const double value = double(CGAL::parameters::get_parameter(np, tag));
    check_positive_parameter(value, name);
    return value;
  }
}

/// A count parameter (a number of IMFs, iterations, passes...): its value, or
/// `default_value` when not given, checked to be a whole number in
/// [minimum, maximum] before any conversion to an unsigned type (a negative int
/// must not become 2^64). Throws `Invalid_input`.
template <typename TagType, typename NamedParameters>
std::size_t count_parameter(const NamedParameters& np, TagType tag, const char* name,
                            std::size_t default_value, std::size_t minimum, std::size_t maximum)
{
  double value = double(default_value);
  if constexpr (!CGAL::parameters::is_default_parameter<NamedParameters, TagType>::value)
    value = double(CGAL::parameters::get_parameter(np, tag));
  else
    (void)np, (void)tag;
  if (!(std::isfinite(value) && value == std::floor(value) && value >= double(minimum) &&
        value <= double(maximum))) {
    std::ostringstream os;
    os << "parameter " << name << " = " << value << " must be a whole number in [" << minimum
       << ", " << maximum << "]";
    throw Invalid_input(os.str());
  }
  return std::size_t(value);
}

/// CGAL's `callback` named parameter, or an empty function.
template <typename NamedParameters>
std::function<bool(double)> callback_parameter(const NamedParameters& np)
{
  return CGAL::parameters::choose_parameter(
    CGAL::parameters::get_parameter(np, CGAL::internal_np::callback), std::function<bool(double)>());
}

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_NAMED_PARAMETERS_H
