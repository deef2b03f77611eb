// Explicit instantiations of the comparison filters (EKF, CF, Madgwick, Mahony) for float and
// double.
#include "azimuth/core/filters/complementary.hpp"
#include "azimuth/core/filters/ekf.hpp"
#include "azimuth/core/filters/madgwick.hpp"
#include "azimuth/core/filters/mahony.hpp"

namespace azimuth {
template class Ekf<float>;
template class Ekf<double>;
template class Complementary<float>;
template class Complementary<double>;
template class Madgwick<float>;
template class Madgwick<double>;
template class Mahony<float>;
template class Mahony<double>;
}  // namespace azimuth
