// Explicit instantiations of the paper's q-KF (eqs. 18-30) for float and double.
#include "azimuth/core/filters/paper_qkf.hpp"

namespace azimuth {
template class PaperQkf<float>;
template class PaperQkf<double>;
}  // namespace azimuth
