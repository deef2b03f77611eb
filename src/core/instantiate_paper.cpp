// Explicit instantiations of the paper's q-KF (eqs. 18-30) for float and double.
#include "azimuth/core/qkf.hpp"

namespace azimuth {
template class Qkf<float>;
template class Qkf<double>;
}  // namespace azimuth
