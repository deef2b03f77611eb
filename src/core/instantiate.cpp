// Explicit instantiations of the core's filters for float and double. This file is compiled
// with -fno-exceptions -fno-rtti (see CMakeLists.txt), and for Cortex-M4F by embedded/.
#include "azimuth/core/filters.hpp"

namespace azimuth {
template class Qkf<float>;
template class Qkf<double>;
template class AdaptiveQkf<float>;
template class AdaptiveQkf<double>;
template class Ekf<float>;
template class Ekf<double>;
template class Complementary<float>;
template class Complementary<double>;
template class Madgwick<float>;
template class Madgwick<double>;
template class Mahony<float>;
template class Mahony<double>;
}  // namespace azimuth
