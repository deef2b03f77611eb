/* Azimuth's C API (C99; usable from C, C++ and any foreign-function interface).
 *
 * The filters of the heap-free core behind a plain C boundary, for firmware: no heap, no
 * exceptions, no RTTI, nothing but this header (and azimuth_params.h, which it includes) at the
 * boundary. The filter object is opaque and allocated by the caller (static, on the stack, in
 * a struct of theirs): its size is a compile-time constant, AZ_QKF_SIZE.
 *
 *   az_qkf f;
 *   az_qkf_init(&f, NULL, 100.0f);                        // defaults, a 100 Hz sensor
 *   uint32_t flags = az_qkf_update(&f, gyr, acc, mag, 0.01f);
 *   az_real q[4]; az_qkf_quaternion(&f, q);               // q_nb = (w, x, y, z)
 *
 * Conventions (as the C++ core's; docs/embedded.md):
 *   - SI units: gyr_b [rad/s], acc_b [m/s^2] (specific force: +g up at rest), dt [s], angles
 *     [rad]; a parameter whose name ends in _deg is in degrees. The default filter uses only the
 *     magnetometer's directions and its norm relative to the learnt one: mag_b in any unit.
 *   - Frames: b is the sensor's body frame, n is NED (x north, y east, z down). The quaternion
 *     q_nb is Hamilton, scalar first, and maps body to navigation: v_n = q_nb * v_b * conj(q_nb).
 *     North is magnetic north, or true north with a declination set.
 *   - Euler angles: ZYX (yaw, then pitch, then roll), q_nb = Rz(yaw) Ry(pitch) Rx(roll).
 *   - A missing sensor reading: a NULL pointer or NaN components.
 *   - az_real is float; defining AZ_DOUBLE (for the library and its user alike) makes it double.
 *     The two builds' symbols differ (the double ones end in _f64), so they cannot be mixed.
 */
#ifndef AZIMUTH_AZIMUTH_H
#define AZIMUTH_AZIMUTH_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifdef AZ_DOUBLE
typedef double az_real;
/* The double build's symbols. */
#define az_error_text az_error_text_f64
#define az_qkf_params_default az_qkf_params_default_f64
#define az_qkf_param_set az_qkf_param_set_f64
#define az_qkf_param_count az_qkf_param_count_f64
#define az_qkf_param_name az_qkf_param_name_f64
#define az_qkf_init az_qkf_init_f64
#define az_qkf_set_params az_qkf_set_params_f64
#define az_qkf_get_params az_qkf_get_params_f64
#define az_qkf_refused_param az_qkf_refused_param_f64
#define az_qkf_reset az_qkf_reset_f64
#define az_qkf_update az_qkf_update_f64
#define az_qkf_quaternion az_qkf_quaternion_f64
#define az_qkf_euler az_qkf_euler_f64
#define az_qkf_heading az_qkf_heading_f64
#define az_qkf_true_heading az_qkf_true_heading_f64
#define az_qkf_bias az_qkf_bias_f64
#define az_qkf_uncertainty az_qkf_uncertainty_f64
#define az_qkf_save az_qkf_save_f64
#define az_qkf_restore az_qkf_restore_f64
#define az_paper_qkf_params_default az_paper_qkf_params_default_f64
#define az_paper_qkf_init az_paper_qkf_init_f64
#define az_paper_qkf_update az_paper_qkf_update_f64
#define az_paper_qkf_quaternion az_paper_qkf_quaternion_f64
#define az_paper_qkf_euler az_paper_qkf_euler_f64
#define az_status_name az_status_name_f64
#define az_status_text az_status_text_f64
#define az_calibration_apply az_calibration_apply_f64
#else
typedef float az_real;
#endif

#define AZ_VERSION_MAJOR 0
#define AZ_VERSION_MINOR 1

/* Return codes of the functions that can fail. */
typedef enum az_error {
  AZ_OK = 0,
  AZ_ERR_NULL = 1,             /* a required pointer is NULL */
  AZ_ERR_NOT_INITIALISED = 2,  /* the object was not initialised by its _init function */
  AZ_ERR_PARAM_NOT_FINITE = 3, /* a parameter is NaN or infinite: az_qkf_refused_param() names it */
  AZ_ERR_PARAM_RANGE = 4,      /* a parameter is outside its range: az_qkf_refused_param() */
  AZ_ERR_PARAM_SWITCH = 5,     /* a switch is neither 0 nor 1 */
  AZ_ERR_PARAM_UNKNOWN = 6,    /* no parameter of that name */
  AZ_ERR_RATE = 7,             /* the rate is negative, NaN or infinite */
  AZ_ERR_STATE_SIZE = 8,       /* the state buffer is smaller than AZ_QKF_STATE_SIZE */
  AZ_ERR_STATE_FORMAT = 9,     /* not a saved state, or one of another version or build */
  AZ_ERR_STATE_CORRUPT = 10    /* a saved state whose checksum does not match */
} az_error;

/* A short text for an error code ("a parameter is outside its range"). */
const char* az_error_text(az_error e);

#include "azimuth/azimuth_params.h"

/* ------------------------------------------------------------------------------------------ */
/* The default filter (qkf): attitude and gyro bias, rest, acceleration and magnetic
 * disturbance handling. The same code as azimuth::Qkf<float> (docs/qkf.md). */

/* Object sizes [bytes]: upper bounds of the C++ objects on every supported target, checked by
 * static assertions where the library is compiled. */
#ifdef AZ_DOUBLE
#define AZ_QKF_SIZE 2560
#define AZ_PAPER_QKF_SIZE 512
#else
#define AZ_QKF_SIZE 1536
#define AZ_PAPER_QKF_SIZE 320
#endif

/* Aligned as strictly as any scalar of the platform. */
typedef union az_align_ {
  long double ld;
  double d;
  int64_t i;
  void* p;
} az_align_;

typedef struct az_qkf {
  union {
    unsigned char bytes[AZ_QKF_SIZE];
    az_align_ align;
  } opaque;
} az_qkf;

/* Euler angles [rad], ZYX, of q_nb. */
typedef struct az_euler {
  az_real roll, pitch, yaw;
} az_euler;

/* 1-sigma uncertainties of the estimate. */
typedef struct az_uncertainty {
  az_real tilt;    /* [rad] the larger of the two horizontal axes */
  az_real heading; /* [rad] */
  az_real bias[3]; /* [rad/s] of the gyro bias, body axes */
} az_uncertainty;

/* Fills p with the defaults (the same as AZ_QKF_PARAMS_DEFAULT). */
void az_qkf_params_default(az_qkf_params* p);

/* Sets the parameter named `name` (as `azimuth fuse --param name=value` types it, in the unit of
 * the table: docs/parameters.md) in p, after checking it; p is unchanged on error. */
az_error az_qkf_param_set(az_qkf_params* p, const char* name, double value);

/* The parameters' names, in the table's order (NULL beyond the last). */
size_t az_qkf_param_count(void);
const char* az_qkf_param_name(size_t index);

/* Initialises f. params NULL: the defaults. rate_hz: the sensor's nominal sample rate [Hz]
 * (coefficients ready before the first sample, gaps judged against it); 0: learnt from dt.
 * A parameter out of range is refused: the code says why, az_qkf_refused_param() names it, and
 * the filter runs with the defaults (every update reports AZ_STATUS_PARAMS_REFUSED) until
 * az_qkf_set_params() is given valid ones. */
az_error az_qkf_init(az_qkf* f, const az_qkf_params* params, az_real rate_hz);

/* Replaces the parameters (the state is kept); refused as in az_qkf_init. */
az_error az_qkf_set_params(az_qkf* f, const az_qkf_params* params);
/* The parameters in use. */
az_error az_qkf_get_params(const az_qkf* f, az_qkf_params* params);
/* The name of the parameter refused by the last init or set_params, or NULL. */
const char* az_qkf_refused_param(const az_qkf* f);

/* Back to the state after init (the parameters are kept). */
void az_qkf_reset(az_qkf* f);

/* One sample: gyr_b [rad/s], acc_b [m/s^2], mag_b [any unit], dt [s] since the previous sample
 * (0 for the first). NULL or NaN components mark a missing reading. Returns the status bits
 * (AZ_STATUS_*) of this sample; AZ_STATUS_NOT_INITIALISED for an object never initialised. */
uint32_t az_qkf_update(az_qkf* f, const az_real gyr_b[3], const az_real acc_b[3],
                       const az_real mag_b[3], az_real dt);

/* q_nb as (w, x, y, z). NaN before the first usable accelerometer sample. */
void az_qkf_quaternion(const az_qkf* f, az_real q_wxyz[4]);
az_euler az_qkf_euler(const az_qkf* f);
/* Heading [rad] in [0, 2 pi), clockwise from north as the parameters define it (magnetic north,
 * or true north with declination_deg set). */
az_real az_qkf_heading(const az_qkf* f);
/* Heading [rad] in [0, 2 pi) from true north, for a declination [rad] (east positive) given
 * here rather than in the parameters. */
az_real az_qkf_true_heading(const az_qkf* f, az_real declination);
/* The gyro bias estimate b_b [rad/s] (subtracted from the readings). */
void az_qkf_bias(const az_qkf* f, az_real bias_b[3]);
az_uncertainty az_qkf_uncertainty(const az_qkf* f);

/* Save and restore (for non-volatile memory): the whole filter, parameters included, as a byte
 * blob of AZ_QKF_STATE_SIZE bytes with a format tag, a version and a checksum. A blob restores
 * only into the library build (version, az_real, target) that saved it. Restored, the filter
 * continues exactly (bit for bit) as the one that saved it would have. */
#define AZ_QKF_STATE_SIZE (AZ_QKF_SIZE + 16)
az_error az_qkf_save(const az_qkf* f, void* blob, size_t size);
az_error az_qkf_restore(az_qkf* f, const void* blob, size_t size);

/* ------------------------------------------------------------------------------------------ */
/* The paper's q-KF (Chu et al. 2017, eqs. 18-30), as printed: for comparison. */

typedef struct az_paper_qkf {
  union {
    unsigned char bytes[AZ_PAPER_QKF_SIZE];
    az_align_ align;
  } opaque;
} az_paper_qkf;

void az_paper_qkf_params_default(az_paper_qkf_params* p);
az_error az_paper_qkf_init(az_paper_qkf* f, const az_paper_qkf_params* params);
uint32_t az_paper_qkf_update(az_paper_qkf* f, const az_real gyr_b[3], const az_real acc_b[3],
                             const az_real mag_b[3], az_real dt);
void az_paper_qkf_quaternion(const az_paper_qkf* f, az_real q_wxyz[4]);
az_euler az_paper_qkf_euler(const az_paper_qkf* f);

/* ------------------------------------------------------------------------------------------ */
/* Status bits (AZ_STATUS_* in azimuth_params.h, generated from the core's table). */

/* The name ("MAG_REJECTED") and text (when it is set, what the filter does) of the lowest bit
 * set in flags; NULL for 0 or an unknown bit. The texts take about 2.5 kB of flash, linked only
 * when these are called. */
const char* az_status_name(uint32_t flags);
const char* az_status_text(uint32_t flags);

/* ------------------------------------------------------------------------------------------ */
/* Sensor calibration, as `azimuth calibrate` fits it and `azimuth calibrate export --format
 * c-header` writes it: for each sensor present, out = M raw + o, with M row-major (column
 * vectors: out[i] = sum_j M[3 i + j] raw[j] + o[i]). Outputs: gyr_b [rad/s], acc_b [m/s^2],
 * mag_b [uT, or the unit-free field of a fit without the field's strength]. */
typedef struct az_sensor_model {
  az_real M[9];
  az_real o[3];
} az_sensor_model;

typedef struct az_calibration {
  bool has_gyr, has_acc, has_mag;
  az_sensor_model gyr, acc, mag;
} az_calibration;

/* Applies the models present, in place (a NULL reading is skipped; NaN stays NaN). */
void az_calibration_apply(const az_calibration* c, az_real gyr[3], az_real acc[3], az_real mag[3]);

#ifdef __cplusplus
}
#endif

#endif /* AZIMUTH_AZIMUTH_H */
