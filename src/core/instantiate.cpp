// Explicit instantiations of the default filter for float and double. The core's filters are
// instantiated in three translation units (this one, instantiate_paper.cpp, instantiate_others.cpp)
// so that each compiles in parallel and within a modest amount of memory. Compiled with
// -fno-exceptions -fno-rtti (see CMakeLists.txt), and for Cortex-M4F by embedded/.
#include "azimuth/core/filters/qkf.hpp"

namespace azimuth {
template class Qkf<float>;
template class Qkf<double>;
}  // namespace azimuth
