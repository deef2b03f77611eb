// How a sensor's axes lie in the body frame (host side): the --axes, --gyr-axes, --acc-axes and
// --mag-axes options, the calibration file's "mounting" section, and the 24 right-handed signed
// permutations the unit check tries.
//
// Convention (x-io Fusion's FusionAxesSwap follows the same one): "y,x,-z" names, for the body's
// x, y and z in turn, the sensor axis that gives it: body x = sensor y, body y = sensor x,
// body z = -sensor z. As a matrix, v_b = R_bs v_s with row i of R_bs the named axis.
// A general mounting is a rotation: "q:w,x,y,z" (q_bs, Hamilton, scalar first: v_b = q_bs * v_s)
// or "rpy_deg:roll,pitch,yaw" (R_bs = Rz(yaw) Ry(pitch) Rx(roll), the sensor's attitude in the
// body frame).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "azimuth/core/math/types.hpp"
#include "azimuth/core/models/sensor_models.hpp"

namespace azimuth::io {

/// R_bs from a spec (above). Throws std::invalid_argument naming `option` for a bad spec, an axis
/// used twice, a left-handed (mirror) permutation, or a quaternion far from unit length.
Mat3<double> parseAxes(const std::string& spec, const std::string& option);
/// "y,x,-z" when R_bs is a signed permutation (within 1e-9), else "".
std::string axesName(const Mat3<double>& r_bs);
/// axesName, or "q:w,x,y,z" (6 decimals) for any other rotation.
std::string describeAxes(const Mat3<double>& r_bs);
/// Sets `cal`'s mounting from the specs of the part (`axes`: its gyroscope's and accelerometer's
/// axes in the body frame) and of each sensor (its axes in the part's): v_b = R_axes R_sensor v_s;
/// an empty spec is the identity. `names` name the four in errors (--axes, --gyr-axes, ...).
void setMounting(SensorCalibration<double>& cal, const std::string& axes, const std::string& gyr,
                 const std::string& acc, const std::string& mag,
                 const std::array<const char*, 4>& names);
/// The 24 right-handed signed permutations (rotations by multiples of 90 deg), identity first.
const std::vector<Mat3<double>>& rightHandedPermutations();

}  // namespace azimuth::io
