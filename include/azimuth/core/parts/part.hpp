// What every part of the default filter is (heap-free): a struct with
//   Params        what the filter sets from its own parameters (units in each field's comment)
//   Coefficients  what setup(dt) derives from the params and the measurement interval dt
//   State         what changes from one interval to the next
//   update(params, coefficients, state, inputs...) -> Decision  (what the filter then does)
// Setup<Part> holds a part's params and coefficients together, as the filter's coefficients do.
#pragma once

namespace azimuth::parts {

template <typename Part>
struct Setup {
  typename Part::Params p;
  typename Part::Coefficients c;
};

}  // namespace azimuth::parts
