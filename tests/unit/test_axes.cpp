// The mounting specs of --axes / --gyr-axes / --acc-axes / --mag-axes (io/axes.hpp): the 24
// right-handed signed permutations enumerated independently here (every signed permutation,
// kept when its determinant is +1), their names read back, the mirror images refused, and the
// quaternion and roll-pitch-yaw forms against the permutations they equal.
#include <gtest/gtest.h>

#include <set>
#include <stdexcept>
#include <string>

#include "azimuth/core/math/quaternion.hpp"
#include "azimuth/io/axes.hpp"

using namespace azimuth;

namespace {
/// Every signed permutation as its spec and matrix (48), built without io/axes.hpp.
struct Signed {
  std::string spec;
  Mat3<double> r;
};
std::vector<Signed> allSigned() {
  std::vector<Signed> out;
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& p : perms)
    for (int signs = 0; signs < 8; ++signs) {
      Signed s;
      s.r.setZero();
      for (int i = 0; i < 3; ++i) {
        const bool neg = (signs >> i) & 1;
        s.r(i, p[i]) = neg ? -1 : 1;
        s.spec += std::string(i ? "," : "") + (neg ? "-" : "") + "xyz"[p[i]];
      }
      out.push_back(s);
    }
  return out;
}
}  // namespace

TEST(Axes, TheTwentyFourRightHandedOrdersParseToTheirMatrixAndNameBack) {
  int right = 0;
  for (const auto& s : allSigned()) {
    if (s.r.determinant() < 0) continue;
    ++right;
    const Mat3<double> r = io::parseAxes(s.spec, "--axes");
    EXPECT_EQ(r, s.r) << s.spec;
    EXPECT_EQ(io::axesName(r), s.spec);
    EXPECT_NEAR((r * r.transpose() - Mat3<double>::Identity()).norm(), 0, 1e-15);
  }
  EXPECT_EQ(right, 24);
  // The list the unit check tries: the same 24, identity first, no repeats.
  const auto& list = io::rightHandedPermutations();
  ASSERT_EQ(list.size(), 24u);
  EXPECT_TRUE(list[0].isIdentity(0));
  std::set<std::string> names;
  for (const auto& r : list) names.insert(io::axesName(r));
  EXPECT_EQ(names.size(), 24u);
  EXPECT_EQ(names.count(""), 0u);
}

TEST(Axes, TheConventionIsBodyAxisFromTheNamedSensorAxis) {
  // y,x,-z: body x = sensor y, body y = sensor x, body z = -sensor z.
  const Vec3<double> v_s(1, 2, 3);
  EXPECT_EQ(Vec3<double>(io::parseAxes("y,x,-z", "--mag-axes") * v_s), Vec3<double>(2, 1, -3));
  EXPECT_EQ(Vec3<double>(io::parseAxes(" +Y, X ,-Z", "--mag-axes") * v_s), Vec3<double>(2, 1, -3));
}

TEST(Axes, MirrorImagesAndMalformedSpecsAreRefusedNamingTheOption) {
  for (const auto& s : allSigned()) {
    if (s.r.determinant() > 0) continue;
    try {
      io::parseAxes(s.spec, "--mag-axes");
      ADD_FAILURE() << s.spec << " accepted";
    } catch (const std::invalid_argument& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("--mag-axes: '" + s.spec + "' is a mirror image"), std::string::npos) << m;
      // The suggestion offered is itself a right-handed order.
      const auto q = m.rfind('(');
      const std::string hint = m.substr(q + 1, m.size() - q - 3);
      EXPECT_NO_THROW(io::parseAxes(hint, "x")) << m;
    }
  }
  for (const char* bad : {"x,y", "x,x,z", "x,y,w", "", "x,y,z,x", "q:1,0,0", "q:2,0,0,0",
                          "rpy_deg:0,0", "rpy_deg:0,a,0", "q:nan,0,0,0"})
    EXPECT_THROW(io::parseAxes(bad, "--axes"), std::invalid_argument) << bad;
}

TEST(Axes, QuaternionAndRollPitchYawFormsAgreeWithThePermutationTheyEqual) {
  // A sensor turned 90 deg about the body's z: sensor x along body y, so body x = -sensor y.
  const Mat3<double> p = io::parseAxes("-y,x,z", "--axes");
  const double h = std::sqrt(0.5);
  EXPECT_NEAR((io::parseAxes("rpy_deg:0,0,90", "--axes") - p).norm(), 0, 1e-12);
  EXPECT_NEAR(
      (io::parseAxes("q:" + std::to_string(h) + ",0,0," + std::to_string(h), "--axes") - p).norm(),
      0, 1e-6);
  EXPECT_EQ(io::describeAxes(io::parseAxes("rpy_deg:0,0,90", "--axes")), "-y,x,z");
  // v_b = q_bs * v_s for a general rotation, and the description reads back.
  const Mat3<double> r = io::parseAxes("rpy_deg:10,-20,30", "--axes");
  const std::string d = io::describeAxes(r);
  ASSERT_EQ(d.rfind("q:", 0), 0u) << d;
  EXPECT_NEAR((io::parseAxes(d, "--axes") - r).norm(), 0, 1e-5);
  const Quaternion<double> q = Quaternion<double>::fromRotationMatrix(r);
  const Vec3<double> v(0.3, -1.2, 2.0);
  EXPECT_NEAR((q.rotate(v) - r * v).norm(), 0, 1e-12);
}
