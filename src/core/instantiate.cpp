// Explicit instantiations of the core's templates for float and double. This file is compiled
// with -fno-exceptions -fno-rtti (see CMakeLists.txt), and for Cortex-M4F by embedded/.
#include "azimuth/core/qkf.hpp"

namespace azimuth {
template class Qkf<float>;
template class Qkf<double>;
}  // namespace azimuth
