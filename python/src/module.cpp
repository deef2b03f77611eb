// The Python extension azimuth._core (pybind11): the filters, calibration fits, simulator and
// error metrics of the C++ library, numpy in and numpy out. Built from the same sources as the
// C++ library; the pure-Python layer (python/azimuth/__init__.py) arranges it into the package.
// Units are SI (rad, rad/s, m/s^2, s; the magnetometer in any unit); quaternions Hamilton,
// scalar first (w, x, y, z), sensor to navigation frame.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdio>
#include <mutex>
#include <stdexcept>
#include <string>

#include "azimuth/calib/calibration_file.hpp"
#include "azimuth/calib/fits.hpp"
#include "azimuth/core/models/wmm.hpp"
#include "azimuth/core/status.hpp"
#include "azimuth/eval/metrics.hpp"
#include "azimuth/io/axes.hpp"
#include "azimuth/paper/values.hpp"
#include "azimuth/run/any_filter.hpp"
#include "azimuth/run/fuse.hpp"
#include "azimuth/run/offline.hpp"
#include "azimuth/run/sensor_files.hpp"
#include "azimuth/sim/simulator.hpp"

namespace py = pybind11;
using namespace azimuth;
using V = Vec3<double>;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

namespace {

NavFrame parseFrame(const std::string& f) {
  if (f == "ned") return NavFrame::kNed;
  if (f == "enu") return NavFrame::kEnu;
  throw py::value_error("frame must be 'ned' or 'enu', not '" + f + "'");
}

/// obj as an array (AsArray = py::array) or as C-contiguous float64 (Array): ValueError naming the
/// argument, `what` saying why, when it cannot be; a MemoryError stays a MemoryError.
template <typename AsArray>
AsArray converted(const py::object& obj, const char* name, const char* what) {
  try {
    return AsArray(obj);
  } catch (py::error_already_set& e) {
    if (e.matches(PyExc_MemoryError)) throw;
    throw py::value_error(std::string(name) + ": " + what);
  }
}

/// An (N, cols) float array from a Python object; ValueError naming the argument otherwise.
/// C-contiguous float64 input is used as it is (no copy).
Array matrix(const py::object& obj, const char* name, py::ssize_t cols, py::ssize_t rows = -1) {
  const py::array raw = converted<py::array>(obj, name, "expected an array of numbers");
  const char kind = raw.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    throw py::value_error(std::string(name) + ": expected numbers, got dtype " +
                          std::string(py::str(raw.dtype())));
  Array a = converted<Array>(raw, name, "cannot be read as float64");
  if (a.ndim() != 2 || a.shape(1) != cols)
    throw py::value_error(
        std::string(name) + ": expected shape (N, " + std::to_string(cols) + "), got " +
        std::string(py::str(
            py::tuple(py::cast(std::vector<py::ssize_t>(a.shape(), a.shape() + a.ndim()))))));
  if (rows >= 0 && a.shape(0) != rows)
    throw py::value_error(std::string(name) + ": expected " + std::to_string(rows) + " rows, got " +
                          std::to_string(a.shape(0)));
  return a;
}
Array vector1(const py::object& obj, const char* name, py::ssize_t rows) {
  const py::array raw = converted<py::array>(obj, name, "expected an array of numbers");
  if (raw.dtype().kind() != 'f' && raw.dtype().kind() != 'i' && raw.dtype().kind() != 'u')
    throw py::value_error(std::string(name) + ": expected an array of numbers");
  Array a = converted<Array>(raw, name, "expected an array of numbers");
  if (a.ndim() != 1 || a.shape(0) != rows)
    throw py::value_error(std::string(name) + ": expected shape (" + std::to_string(rows) + ",)");
  return a;
}
V vec3(const py::object& obj, const char* name) {
  if (obj.is_none()) return V::Constant(std::nan(""));
  const Array a = converted<Array>(obj, name, "expected 3 numbers");
  if (a.ndim() != 1 || a.shape(0) != 3)
    throw py::value_error(std::string(name) + ": expected 3 numbers");
  return {a.at(0), a.at(1), a.at(2)};
}
py::array_t<double> toArray(const V& v) {
  py::array_t<double> a(3);
  for (int i = 0; i < 3; ++i) a.mutable_at(i) = v(i);
  return a;
}

std::map<std::string, double> paramsFrom(const py::dict& kw) {
  std::map<std::string, double> out;
  for (const auto& [k, v] : kw) {
    const std::string name = py::str(k);
    if (py::isinstance<py::bool_>(v))
      out[name] = v.cast<bool>() ? 1.0 : 0.0;
    else
      out[name] = v.cast<double>();
  }
  return out;
}

/// A filter by name: streaming and batch. Everything goes through run::Fuser, as in `azimuth fuse`.
/// The time of each row of a batch: t (1), dt per row or one dt for all (2), or the rate (0).
struct BatchTimes {
  Array t, dts;
  int mode = 0;
  BatchTimes(const py::object& t_o, const py::object& dt_o, py::ssize_t n, double rate) {
    if (!t_o.is_none() && !dt_o.is_none()) throw py::value_error("give t or dt, not both");
    mode = !t_o.is_none() ? 1 : (!dt_o.is_none() ? 2 : 0);
    if (mode == 1) t = vector1(t_o, "t", n);
    if (mode == 2) {
      if (py::isinstance<py::float_>(dt_o) || py::isinstance<py::int_>(dt_o)) {
        dts = Array(n);
        for (py::ssize_t k = 0; k < n; ++k) dts.mutable_at(k) = dt_o.cast<double>();
      } else {
        dts = vector1(dt_o, "dt", n);
      }
    }
    if (mode == 0 && !(rate > 0)) throw py::value_error("give t or dt, or a rate to the filter");
    if (mode == 1)
      for (py::ssize_t k = 1; k < n; ++k)
        if (!(t.at(k) >= t.at(k - 1)))
          throw py::value_error("t: time goes backwards at row " + std::to_string(k));
  }
};

/// The (N, 3) arrays of a batch call, checked: gyr, acc and (unless None) mag.
struct BatchArrays {
  Array gyr, acc, mag;
  py::ssize_t n;
  bool has_mag;
  BatchArrays(const py::object& g, const py::object& a, const py::object& m)
      : gyr(matrix(g, "gyr", 3)), n(gyr.shape(0)), has_mag(!m.is_none()) {
    acc = matrix(a, "acc", 3, n);
    if (has_mag) mag = matrix(m, "mag", 3, n);
  }
};

/// A Filter's lock: one thread at a time uses it. update_batch runs without the GIL, so a second
/// thread could otherwise update, reset or read the filter in the middle of a batch (wrong
/// quaternions, a crash). Waiting for the lock releases the GIL, so that the batch that holds it
/// can finish.
class FilterLock {
 public:
  explicit FilterLock(std::mutex& m) : lock_(m, std::defer_lock) {
    if (lock_.try_lock()) return;
    py::gil_scoped_release release;
    lock_.lock();
  }

 private:
  std::unique_lock<std::mutex> lock_;
};

/// The arrays of update_batch, one row per sample, and the row written into them.
struct BatchOut {
  py::array_t<double> q, e, h, b, gravity, lin_acc, lin_acc_n, tilt_sigma, heading_sigma,
      bias_sigma, hard_iron;
  py::array_t<std::uint32_t> st;
  explicit BatchOut(py::ssize_t n)
      : q({n, py::ssize_t(4)}),
        e({n, py::ssize_t(3)}),
        h(n),
        b({n, py::ssize_t(3)}),
        gravity({n, py::ssize_t(3)}),
        lin_acc({n, py::ssize_t(3)}),
        lin_acc_n({n, py::ssize_t(3)}),
        tilt_sigma(n),
        heading_sigma(n),
        bias_sigma({n, py::ssize_t(3)}),
        hard_iron({n, py::ssize_t(3)}),
        st(n) {}
  static void put3(py::array_t<double>& a, py::ssize_t k, const V& v) {
    double* p = a.mutable_data() + 3 * k;
    p[0] = v(0);
    p[1] = v(1);
    p[2] = v(2);
  }
  /// Called with the GIL released: raw pointers only.
  void put(py::ssize_t k, const run::FusedRow& r) {
    double* qo = q.mutable_data() + 4 * k;
    qo[0] = r.q_nb.w;
    qo[1] = r.q_nb.x;
    qo[2] = r.q_nb.y;
    qo[3] = r.q_nb.z;
    put3(e, k, V(r.euler.yaw, r.euler.pitch, r.euler.roll));
    h.mutable_data()[k] = r.heading;
    put3(b, k, r.gyr_bias_b);
    put3(gravity, k, r.gravity_b);
    put3(lin_acc, k, r.lin_acc_b);
    put3(lin_acc_n, k, r.lin_acc_n);
    tilt_sigma.mutable_data()[k] = r.tilt_sigma;
    heading_sigma.mutable_data()[k] = r.heading_sigma;
    put3(bias_sigma, k, r.bias_sigma_b);
    put3(hard_iron, k, r.hard_iron_b);
    st.mutable_data()[k] = r.status;
  }
  py::dict dict() const {
    py::dict d;
    d["quaternion"] = q;
    d["euler"] = e;
    d["heading"] = h;
    d["bias"] = b;
    d["status"] = st;
    d["gravity"] = gravity;
    d["lin_acc"] = lin_acc;
    d["lin_acc_n"] = lin_acc_n;
    d["tilt_sigma"] = tilt_sigma;
    d["heading_sigma"] = heading_sigma;
    d["bias_sigma"] = bias_sigma;
    d["hard_iron"] = hard_iron;
    return d;
  }
};

class PyFilter {
 public:
  PyFilter(const std::string& name, double rate, const std::string& frame, const py::dict& params)
      : name_(name), rate_(rate) {
    if (!(rate >= 0) || !std::isfinite(rate))
      throw py::value_error("rate must be a positive number [Hz]");
    try {
      filter_ = run::makeFilter(name, paramsFrom(params));
    } catch (const std::invalid_argument& e) {
      throw py::value_error(e.what());
    }
    options_.frame = parseFrame(frame);
    options_.computed = run::kOutAll;  // every output is a property and a batch array
    resetFuser();
  }
  void resetFuser() {
    fuser_ = std::make_unique<run::Fuser>(*filter_, options_);
    first_ = true;
    row_ = run::FusedRow();
    const double nan = std::nan("");
    row_.q_nb = Quaternion<double>(nan, nan, nan, nan);
    row_.euler = {nan, nan, nan};
    row_.heading = nan;
    row_.gyr_bias_b = filter_->gyroBias();
    row_.status = kStatusNotInitialised;
  }
  double dtFor(const py::object& dt) const {
    if (!dt.is_none()) return dt.cast<double>();
    if (rate_ > 0) return 1.0 / rate_;
    throw py::value_error("dt is required when the filter has no rate");
  }
  std::uint32_t update(const py::object& gyr, const py::object& acc, const py::object& mag,
                       const py::object& dt) {
    const FilterLock lock(busy_);
    const double d = first_ ? 0.0 : dtFor(dt);
    first_ = false;
    row_ = fuser_->update(vec3(gyr, "gyr"), vec3(acc, "acc"), vec3(mag, "mag"), d);
    return row_.status;
  }
  py::dict updateBatch(const py::object& gyr_o, const py::object& acc_o, const py::object& mag_o,
                       const py::object& t_o, const py::object& dt_o) {
    const FilterLock lock(busy_);
    const BatchArrays in(gyr_o, acc_o, mag_o);
    const Array &gyr = in.gyr, &acc = in.acc, &mag = in.mag;
    const py::ssize_t n = in.n;
    const bool has_mag = in.has_mag;
    const BatchTimes times(t_o, dt_o, n, rate_);
    const Array& t = times.t;
    const Array& dts = times.dts;
    const int time_mode = times.mode;
    BatchOut out(n);
    {
      const double* g = gyr.data();
      const double* a = acc.data();
      const double* m = has_mag ? mag.data() : nullptr;
      const double* tp = time_mode == 1 ? t.data() : nullptr;
      const double* dp = time_mode == 2 ? dts.data() : nullptr;
      const double nan = std::nan("");
      py::gil_scoped_release release;  // the loop runs in C++ only
      run::Fuser& fuser = *fuser_;
      const bool first = first_;
      const double t_last = t_last_, step = rate_ > 0 ? 1.0 / rate_ : 0.0;
      run::FusedRow row = row_;
      for (py::ssize_t k = 0; k < n; ++k) {
        double dt = 0;
        if (!(first && k == 0)) {
          if (tp)
            dt = k == 0 ? tp[0] - t_last : tp[k] - tp[k - 1];
          else if (dp)
            dt = dp[k];
          else
            dt = step;
        }
        const V mv = m ? V(m[3 * k], m[3 * k + 1], m[3 * k + 2]) : V::Constant(nan);
        row = fuser.update(V(g[3 * k], g[3 * k + 1], g[3 * k + 2]),
                           V(a[3 * k], a[3 * k + 1], a[3 * k + 2]), mv, dt);
        out.put(k, row);
      }
      row_ = row;
      if (n > 0) first_ = false;
      if (tp && n > 0) t_last_ = tp[n - 1];
    }
    return out.dict();
  }
  /// The whole recording smoothed (run::Smoother): qkf's parameters, this filter's frame and
  /// rate; the filter's own state is not touched.
  py::dict smooth(const py::object& gyr_o, const py::object& acc_o, const py::object& mag_o,
                  const py::object& t_o, const py::object& dt_o) {
    const FilterLock lock(busy_);
    const BatchArrays in(gyr_o, acc_o, mag_o);
    const BatchTimes times(t_o, dt_o, in.n, rate_);
    std::unique_ptr<run::Smoother> sm;
    try {
      sm = std::make_unique<run::Smoother>(*filter_, options_);
    } catch (const std::invalid_argument& e) {
      throw py::value_error(e.what());
    }
    const py::ssize_t n = in.n;
    BatchOut out(n);
    {
      const double *g = in.gyr.data(), *a = in.acc.data(),
                   *m = in.has_mag ? in.mag.data() : nullptr;
      const double step = rate_ > 0 ? 1.0 / rate_ : 0.0;
      py::gil_scoped_release release;
      io::ImuSample s;
      double t = 0;
      for (py::ssize_t k = 0; k < n; ++k) {
        if (times.mode == 1)
          t = times.t.at(k);
        else if (k > 0)
          t += times.mode == 2 ? times.dts.at(k) : step;
        s.t = t;
        s.gyr_b = V(g[3 * k], g[3 * k + 1], g[3 * k + 2]);
        s.acc_b = V(a[3 * k], a[3 * k + 1], a[3 * k + 2]);
        s.mag_b = m ? V(m[3 * k], m[3 * k + 1], m[3 * k + 2]) : V::Constant(std::nan(""));
        sm->add(s);
      }
      sm->run(
          [&](std::size_t k, const run::FusedRow& r) { out.put(static_cast<py::ssize_t>(k), r); });
    }
    return out.dict();
  }
  py::array_t<double> quaternion() {
    const FilterLock lock(busy_);
    py::array_t<double> a(4);
    a.mutable_at(0) = row_.q_nb.w;
    a.mutable_at(1) = row_.q_nb.x;
    a.mutable_at(2) = row_.q_nb.y;
    a.mutable_at(3) = row_.q_nb.z;
    return a;
  }
  py::array_t<double> euler() {
    const FilterLock lock(busy_);
    return toArray(V(row_.euler.yaw, row_.euler.pitch, row_.euler.roll));
  }
  double heading() {
    const FilterLock lock(busy_);
    return row_.heading;
  }
  py::array_t<double> bias() {
    const FilterLock lock(busy_);
    return toArray(row_.gyr_bias_b);
  }
  std::uint32_t status() {
    const FilterLock lock(busy_);
    return row_.status;
  }
  py::dict outputs() {
    const FilterLock lock(busy_);
    py::dict d;
    d["gravity"] = toArray(row_.gravity_b);
    d["lin_acc"] = toArray(row_.lin_acc_b);
    d["lin_acc_n"] = toArray(row_.lin_acc_n);
    d["tilt_sigma"] = row_.tilt_sigma;
    d["heading_sigma"] = row_.heading_sigma;
    d["bias_sigma"] = toArray(row_.bias_sigma_b);
    d["hard_iron"] = toArray(row_.hard_iron_b);
    return d;
  }
  std::string name() const { return name_; }
  double rate() const { return rate_; }
  std::map<std::string, double> parameters() const { return filter_->parameters(); }
  void reset() {
    const FilterLock lock(busy_);
    resetFuser();
  }

 private:
  std::string name_;
  double rate_ = 0;
  run::FuseOptions options_;
  std::unique_ptr<run::AnyFilter> filter_;
  std::unique_ptr<run::Fuser> fuser_;
  run::FusedRow row_;
  bool first_ = true;
  double t_last_ = 0;
  std::mutex busy_;
};

std::vector<V> rows3(const py::object& obj, const char* name) {
  const Array a = matrix(obj, name, 3);
  std::vector<V> out(static_cast<std::size_t>(a.shape(0)));
  for (py::ssize_t k = 0; k < a.shape(0); ++k)
    out[static_cast<std::size_t>(k)] = V(a.at(k, 0), a.at(k, 1), a.at(k, 2));
  return out;
}
py::array_t<double> mat3(const Mat3<double>& m) {
  py::array_t<double> a({3, 3});
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) a.mutable_at(i, j) = m(i, j);
  return a;
}
py::dict linear(const LinearSensorModel<double>& m) {
  py::dict d;
  d["M"] = mat3(m.M);
  d["o"] = toArray(m.o);
  return d;
}
template <typename Fn>
auto calibErrors(Fn&& fn) {
  try {
    return fn();
  } catch (const calib::CalibrationError& e) {
    throw py::value_error(e.what());
  } catch (const std::invalid_argument& e) {
    throw py::value_error(e.what());
  }
}

/// A calibration's mounting: R_bs per sensor.
py::dict mountingDict(const SensorCalibration<double>& c) {
  py::dict mount;
  mount["gyroscope"] = mat3(c.gyr_mount);
  mount["accelerometer"] = mat3(c.acc_mount);
  mount["magnetometer"] = mat3(c.mag_mount);
  return mount;
}

py::dict magFit(const calib::MagCalibration& c) {
  py::dict d;
  d["method"] = calib::magMethodName(c.method);
  d["linear"] = linear(c.linear);
  d["k"] = toArray(c.model.k);
  d["C"] = mat3(c.model.C);
  d["b"] = toArray(c.model.b);
  d["axis_angles_deg"] = mat3(c.model.axisAngles() * (180.0 / kPi<double>));
  d["residual_rms_lsb"] = c.residual_rms_lsb;
  if (c.hasStandardErrors()) {
    d["dip_deg"] = c.dip_deg;
    d["k_std"] = toArray(c.k_std);
    d["b_std"] = toArray(c.b_std);
  }
  d["coverage"] = c.coverage;
  d["norm_spread"] = c.norm_spread;
  d["field_unit"] = c.field_unit;
  d["_json"] = calib::withMagnetometer("", c);
  return d;
}

// simulate(): a scenario's samples as numpy arrays, its session annotations, and the simulated
// sensors' true error models.
void putReadings(py::dict& d, const sim::Scenario& sc) {
  const auto n = static_cast<py::ssize_t>(sc.samples.size());
  py::array_t<double> t(n), q({n, py::ssize_t(4)});
  py::array_t<double> gr({n, py::ssize_t(3)}), ar({n, py::ssize_t(3)}), mr({n, py::ssize_t(3)});
  py::array_t<double> g({n, py::ssize_t(3)}), a({n, py::ssize_t(3)}), mm({n, py::ssize_t(3)});
  for (py::ssize_t k = 0; k < n; ++k) {
    const auto& x = sc.samples[static_cast<std::size_t>(k)];
    t.mutable_at(k) = x.t;
    q.mutable_at(k, 0) = x.q_nb.w;
    q.mutable_at(k, 1) = x.q_nb.x;
    q.mutable_at(k, 2) = x.q_nb.y;
    q.mutable_at(k, 3) = x.q_nb.z;
    for (int i = 0; i < 3; ++i) {
      gr.mutable_at(k, i) = x.gyr_raw(i);
      ar.mutable_at(k, i) = x.acc_raw(i);
      mr.mutable_at(k, i) = x.mag_raw(i);
      g.mutable_at(k, i) = x.gyr_b(i);
      a.mutable_at(k, i) = x.acc_b(i);
      mm.mutable_at(k, i) = x.mag_b(i);
    }
  }
  d["t"] = t;
  d["q_nb"] = q;
  d["gyr_raw"] = gr;
  d["acc_raw"] = ar;
  d["mag_raw"] = mr;
  d["gyr"] = g;
  d["acc"] = a;
  d["mag"] = mm;
}

void putAnnotations(py::dict& d, const sim::Scenario& sc) {
  const auto n = static_cast<py::ssize_t>(sc.samples.size());
  // Session annotations: the platform's encoder angles, the gyro table's rate and axis, the
  // accelerometer's position labels (NaN / "" where they do not apply).
  py::array_t<double> plat({n, py::ssize_t(3)}), rate(n);
  py::list axis, position;
  for (py::ssize_t k = 0; k < n; ++k) {
    const auto& x = sc.samples[static_cast<std::size_t>(k)];
    for (int i = 0; i < 3; ++i) plat.mutable_at(k, i) = x.platform_deg(i);
    rate.mutable_at(k) = x.rate_dps;
    axis.append(x.axis);
    position.append(x.position);
  }
  d["platform_deg"] = plat;
  d["rate_dps"] = rate;
  d["axis"] = axis;
  d["position"] = position;
}

py::dict simulation(const std::string& scenario, unsigned seed, double duration) {
  sim::SensorConfig s = paper::sensors();
  s.seed = seed;
  sim::Scenario sc;
  try {
    sc = sim::runScenario(scenario, s, {}, duration);
  } catch (const std::invalid_argument& e) {
    throw py::value_error(e.what());
  }
  py::dict d;
  putReadings(d, sc);
  putAnnotations(d, sc);
  // The simulated sensors' true error models: what a calibration should recover.
  py::dict truth;
  truth["mag_k"] = toArray(s.mag.k);
  truth["mag_C"] = mat3(s.mag.C);
  truth["mag_b"] = toArray(s.mag.b);
  truth["acc"] = linear(s.acc);
  truth["gyr"] = linear(s.gyr);
  d["truth"] = truth;
  d["name"] = sc.name;
  d["description"] = sc.description;
  d["rate"] = s.rate_hz;
  return d;
}

void bindStatus(py::module_& m) {
  // Status bits: the core's table (include/azimuth/core/status.hpp).
  py::dict flags, texts;
  for (const auto& b : kStatusBits) {
    flags[b.name] = b.bit;
    texts[b.name] = std::string(b.text) + (b.default_filter_only ? " (qkf only)" : "");
  }
  m.attr("STATUS_TEXTS") = texts;
  m.attr("STATUS_FLAGS") = flags;
  m.attr("__version__") = AZIMUTH_VERSION;
}

void bindFilters(py::module_& m) {
  m.def(
      "filters",
      [] {
        py::list out;
        for (const auto& f : run::availableFilters()) {
          py::list params;
          for (const auto& p : f.params) {
            py::dict d;
            d["name"] = p.name;
            d["unit"] = p.unit;
            d["default"] = p.default_value;
            d["min"] = p.min;
            d["max"] = p.max;
            d["zero_is_off"] = p.zero_is_off;
            d["switch"] = p.is_switch;
            d["advanced"] = p.advanced;
            d["help"] = p.help;
            params.append(d);
          }
          py::dict d;
          d["name"] = f.name;
          d["description"] = f.description;
          d["params"] = params;
          out.append(d);
        }
        return out;
      },
      "The filters and their parameters, from the core's parameter tables.");

  py::class_<PyFilter>(m, "Filter")
      .def(py::init<const std::string&, double, const std::string&, const py::dict&>(),
           py::arg("name"), py::arg("rate"), py::arg("frame"), py::arg("params"))
      .def("update", &PyFilter::update, py::arg("gyr"), py::arg("acc"), py::arg("mag") = py::none(),
           py::arg("dt") = py::none())
      .def("update_batch", &PyFilter::updateBatch, py::arg("gyr"), py::arg("acc"),
           py::arg("mag") = py::none(), py::arg("t") = py::none(), py::arg("dt") = py::none())
      .def("smooth", &PyFilter::smooth, py::arg("gyr"), py::arg("acc"), py::arg("mag") = py::none(),
           py::arg("t") = py::none(), py::arg("dt") = py::none())
      .def("reset", &PyFilter::reset)
      .def_property_readonly("quaternion", &PyFilter::quaternion)
      .def_property_readonly("euler", &PyFilter::euler)
      .def_property_readonly("heading", &PyFilter::heading)
      .def_property_readonly("bias", &PyFilter::bias)
      .def_property_readonly("status_bits", &PyFilter::status)
      .def_property_readonly("outputs", &PyFilter::outputs)
      .def_property_readonly("name", &PyFilter::name)
      .def_property_readonly("rate", &PyFilter::rate)
      .def_property_readonly("parameters", &PyFilter::parameters);
}

void bindBenchmarkLoop(py::module_& m) {
  // For the benchmark (bench/python_bench.py): the same loop as update_batch through run::Fuser,
  // as a C++ program would run it, keeping every row in a std::vector (the outputs update_batch
  // returns, in C++'s own containers): what the loop costs without the binding.
  m.def("_loop_only", [](const std::string& name, const py::object& gyr_o, const py::object& acc_o,
                         const py::object& mag_o, double rate) {
    const Array gyr = matrix(gyr_o, "gyr", 3);
    const Array acc = matrix(acc_o, "acc", 3, gyr.shape(0));
    const Array mag = matrix(mag_o, "mag", 3, gyr.shape(0));
    auto filter = run::makeFilter(name);
    run::FuseOptions o;
    run::Fuser fuser(*filter, o);
    double sink = 0;
    py::gil_scoped_release release;
    std::vector<run::FusedRow> rows;
    rows.reserve(static_cast<std::size_t>(gyr.shape(0)));
    const double* g = gyr.data();
    const double* a = acc.data();
    const double* mm = mag.data();
    for (py::ssize_t k = 0; k < gyr.shape(0); ++k) {
      const auto row = fuser.update(
          V(g[3 * k], g[3 * k + 1], g[3 * k + 2]), V(a[3 * k], a[3 * k + 1], a[3 * k + 2]),
          V(mm[3 * k], mm[3 * k + 1], mm[3 * k + 2]), k == 0 ? 0.0 : 1.0 / rate);
      rows.push_back(row);
    }
    for (const auto& r : rows) sink += r.q_nb.w;
    return sink;
  });
}

void bindCalibration(py::module_& m) {
  // ---- calibration ----
  m.def("mag_fit", [](const py::object& raw, const py::object& platform_deg,
                      const std::string& method, const py::object& dip_deg, double field_uT) {
    return calibErrors([&] {
      calib::MagSession s;
      s.raw = rows3(raw, "raw");
      if (!platform_deg.is_none()) {
        s.platform_deg = rows3(platform_deg, "platform_deg");
        if (s.platform_deg.size() != s.raw.size())
          throw py::value_error("platform_deg: expected as many rows as raw");
      } else {
        s.platform_deg.assign(s.raw.size(), V::Constant(std::nan("")));
      }
      calib::MagOptions o;
      if (!dip_deg.is_none()) o.dip_deg = dip_deg.cast<double>();
      o.field_uT = field_uT;
      return magFit(calib::calibrateMag(s, calib::magMethodFromName(method), o));
    });
  });
  m.def("accel_fit", [](const py::object& raw, const std::vector<std::string>& position,
                        std::size_t min_samples) {
    return calibErrors([&] {
      calib::AccelSession s;
      s.raw = rows3(raw, "raw");
      s.position = position.empty() ? std::vector<std::string>(s.raw.size()) : position;
      if (s.position.size() != s.raw.size())
        throw py::value_error("position: expected one label per row");
      calib::AccelOptions o;
      o.min_samples = min_samples;
      const auto c = calib::calibrateAccel(s, o);
      py::dict d;
      d["linear"] = linear(c.fit.model);
      d["residual_rms"] = c.fit.residual_rms;
      d["norm_spread"] = c.norm_spread;
      d["positions"] = c.positions.size();
      d["_json"] = calib::withAccelerometer("", c);
      return d;
    });
  });
  m.def("gyro_fit", [](const py::object& raw, const py::object& rate_dps,
                       const std::vector<std::string>& axis) {
    return calibErrors([&] {
      calib::GyroSession s;
      s.raw = rows3(raw, "raw");
      const auto n = static_cast<py::ssize_t>(s.raw.size());
      if (!rate_dps.is_none()) {
        const Array r = vector1(rate_dps, "rate_dps", n);
        for (py::ssize_t k = 0; k < n; ++k) s.rate_dps.push_back(r.at(k));
        s.axis = axis;
        if (static_cast<py::ssize_t>(s.axis.size()) != n)
          throw py::value_error("axis: expected one label per row");
      } else {
        s.rate_dps.assign(s.raw.size(), std::nan(""));
        s.axis.assign(s.raw.size(), "");
      }
      const auto c = calib::calibrateGyro(s);
      py::dict d;
      d["linear"] = linear(c.fit.model);
      py::array_t<double> K({4, 3});
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 3; ++j) K.mutable_at(i, j) = c.fit_dps.K(i, j);
      d["K_deg_s"] = K;
      d["residual_rms"] = c.fit.residual_rms;
      d["runs"] = c.runs;
      d["_json"] = calib::withGyroscope("", c);
      return d;
    });
  });
}

/// The calibration file as fuse reads it, and the mounting (io/axes.hpp).
void bindCalibrationFile(py::module_& m) {
  m.def("parse_calibration", [](const std::string& text, const std::string& name) {
    return calibErrors([&] {
      const auto c = calib::parseCalibration(text, name);
      py::dict d;
      if (c.has_gyr) d["gyroscope"] = linear(c.gyr);
      if (c.has_acc) d["accelerometer"] = linear(c.acc);
      if (c.has_mag) d["magnetometer"] = linear(c.mag);
      if (c.has_mount) d["mounting"] = mountingDict(c);
      return d;
    });
  });
  // The mounting spec of --axes (io/axes.hpp): R_bs, v_b = R_bs v_s.
  m.def("axes", [](const std::string& spec) {
    return calibErrors([&] { return mat3(azimuth::io::parseAxes(spec, "axes")); });
  });
  m.def("mounting_json", [](const std::string& doc, const std::string& axes, const std::string& gyr,
                            const std::string& acc, const std::string& mag) {
    return calibErrors([&] {
      SensorCalibration<double> c;
      azimuth::io::setMounting(c, axes, gyr, acc, mag, {"axes", "gyr", "acc", "mag"});
      return calib::withMounting(doc, c);
    });
  });
}

/// One sensor's stamps (integers kept exact) and (N, 3) values as a SensorSeries.
run::SensorSeries seriesFrom(const py::object& t_o, const py::object& v_o, const char* kind) {
  run::SensorSeries s;
  s.kind = kind;
  s.path = std::string("<") + kind + ">";
  const py::array t_any = converted<py::array>(t_o, kind, "expected an array of time stamps");
  if (t_any.ndim() != 1)
    throw py::value_error(std::string(kind) + "_t: expected a 1-D array of time stamps");
  const char k = t_any.dtype().kind();
  if (k == 'i' || k == 'u') {
    const auto ti = py::array_t<std::int64_t, py::array::forcecast>::ensure(t_any);
    for (py::ssize_t i = 0; i < ti.shape(0); ++i) {
      s.stamp_int.push_back(ti.at(i));
      s.stamp.push_back(static_cast<double>(ti.at(i)));
    }
  } else {
    const auto td = py::array_t<double, py::array::forcecast>::ensure(t_any);
    s.integer_stamps = false;
    for (py::ssize_t i = 0; i < td.shape(0); ++i) {
      s.stamp.push_back(td.at(i));
      s.stamp_int.push_back(0);
    }
  }
  s.v = rows3(v_o, kind);
  if (s.v.size() != s.stamp.size())
    throw py::value_error(std::string(kind) + ": expected one row per time stamp");
  if (s.v.empty()) throw py::value_error(std::string(kind) + ": no samples");
  for (std::size_t i = 1; i < s.stamp.size(); ++i)
    if (s.stamp[i] < s.stamp[i - 1])
      throw py::value_error(std::string(kind) + "_t: time goes backwards at index " +
                            std::to_string(i));
  return s;
}

void bindSensorFiles(py::module_& m) {
  m.def("merge_sensors", [](const py::object& gyr_t, const py::object& gyr, const py::object& acc_t,
                            const py::object& acc, const py::object& mag_t, const py::object& mag,
                            const std::string& time_unit) {
    run::SensorSeries g = seriesFrom(gyr_t, gyr, "gyr"), a = seriesFrom(acc_t, acc, "acc"), mm;
    const bool has_mag = !mag_t.is_none();
    if (has_mag) mm = seriesFrom(mag_t, mag, "mag");
    std::vector<run::SensorSeries*> all = {&g, &a};
    if (has_mag) all.push_back(&mm);
    io::TimeUnit unit;
    try {
      unit = io::parseTimeUnit(time_unit);
    } catch (const std::invalid_argument& e) {
      throw py::value_error(e.what());
    }
    const std::string origin = run::alignSeries(all, unit);
    const auto rows = run::mergeSensors(g, &a, has_mag ? &mm : nullptr);
    const auto n = static_cast<py::ssize_t>(rows.size());
    py::array_t<double> t(n), go({n, py::ssize_t(3)}), ao({n, py::ssize_t(3)}),
        mo({n, py::ssize_t(3)});
    for (py::ssize_t k = 0; k < n; ++k) {
      const auto& r = rows[static_cast<std::size_t>(k)];
      t.mutable_at(k) = r.t;
      for (int i = 0; i < 3; ++i) {
        go.mutable_at(k, i) = r.gyr_b(i);
        ao.mutable_at(k, i) = r.acc_b(i);
        mo.mutable_at(k, i) = r.mag_b(i);
      }
    }
    py::dict d;
    d["t"] = t;
    d["gyr"] = go;
    d["acc"] = ao;
    d["mag"] = has_mag ? py::object(mo) : py::object(py::none());
    d["origin"] = origin;
    return d;
  });
}

void bindSimulation(py::module_& m) {
  m.def("simulate", &simulation);
  m.def("scenarios", [] { return sim::scenarioList(); });
}

void bindWmm(py::module_& m) {
  // ---- the World Magnetic Model 2025 ----
  m.def(
      "wmm",
      [](double lat_deg, double lon_deg, double height_m, double decimal_year) {
        for (const auto& [name, v] : {std::pair<const char*, double>{"lat_deg", lat_deg},
                                      {"lon_deg", lon_deg},
                                      {"height_m", height_m},
                                      {"decimal_year", decimal_year}})
          if (!std::isfinite(v)) throw py::value_error(std::string(name) + " must be finite");
        if (lat_deg < -90 || lat_deg > 90) throw py::value_error("lat_deg must be in [-90, 90]");
        const auto f = azimuth::wmm::field({lat_deg, lon_deg, height_m, decimal_year});
        py::dict d;
        d["x_nT"] = f.x_nT;
        d["y_nT"] = f.y_nT;
        d["z_nT"] = f.z_nT;
        d["h_nT"] = f.h_nT;
        d["f_nT"] = f.f_nT;
        d["declination_deg"] = azimuth::rad2deg(f.declination_rad);
        d["inclination_deg"] = azimuth::rad2deg(f.inclination_rad);
        d["in_validity"] = f.in_validity;
        return d;
      },
      py::arg("lat_deg"), py::arg("lon_deg"), py::arg("height_m") = 0.0,
      py::arg("decimal_year") = azimuth::wmm::kModelEpoch);
}

void bindEvaluation(py::module_& m) {
  // ---- evaluation ----
  m.def("errors", [](const py::object& est, const py::object& ref, const std::string& est_frame,
                     const std::string& ref_frame) {
    const Array qe = matrix(est, "q_est", 4);
    const Array qr = matrix(ref, "q_ref", 4, qe.shape(0));
    const NavFrame fe = parseFrame(est_frame), fr = parseFrame(ref_frame);
    const py::ssize_t n = qe.shape(0);
    py::array_t<double> total(n), heading(n), incl(n);
    for (py::ssize_t k = 0; k < n; ++k) {
      Quaternion<double> a(qe.at(k, 0), qe.at(k, 1), qe.at(k, 2), qe.at(k, 3));
      const Quaternion<double> b(qr.at(k, 0), qr.at(k, 1), qr.at(k, 2), qr.at(k, 3));
      // NED <-> ENU is a half turn, its own inverse: the same map converts either way.
      if (fe != fr) a = nedToFrame(a, NavFrame::kEnu);
      const auto e = eval::orientationError(a, b);
      total.mutable_at(k) = e.total;
      heading.mutable_at(k) = e.heading;
      incl.mutable_at(k) = e.inclination;
    }
    py::dict d;
    d["total"] = total;
    d["heading"] = heading;
    d["inclination"] = incl;
    return d;
  });
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "Azimuth's C++ core and host libraries (use the azimuth package, not this module)";
  bindStatus(m);
  bindFilters(m);
  bindBenchmarkLoop(m);
  bindCalibration(m);
  bindCalibrationFile(m);
  bindSensorFiles(m);
  bindSimulation(m);
  bindWmm(m);
  bindEvaluation(m);
}
