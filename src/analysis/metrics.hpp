// Accuracy metrics of docs/model.md §7: errors against a reference on the common
// output grid, manifold drift, and the observed-order fit.
#pragma once

#include "sim/run.hpp"

#include <vector>

namespace quadbench {

// Tracking errors of one output row (its derived columns xd and qe), as
// summary.json's final_errors and the sweeps (docs/model.md §14) report them:
// |p − xd| (m), and the geodesic angle between R and the desired attitude
// Rd the controller used (rad, in [0, π]): the rotation angle of
// qe = qd* ⊗ q, 2·atan2(|vec|, |w|), independent of the quaternions' signs.
double position_error(const Sample& row);
double attitude_error(const Sample& row);

struct ErrorMetrics {
  double pos_max = 0.0;    // max |p − p_ref| (m)
  double pos_final = 0.0;  // at the last common time
  double att_max = 0.0;    // max geodesic angle |log(R_refᵀ R)| (rad); R projected first
  double vel_max = 0.0;    // max |v − v_ref| (m/s)
  double rate_max = 0.0;   // max |Ω − Ω_ref| (rad/s)
  double orth_max = 0.0;   // max |RᵀR − I|_F over the run's rows
  double qnorm_max = 0.0;  // max ||q(R)| − 1|, q by Shepperd's formula without normalising
  long common_rows = 0;    // rows compared (same t in both)
  double last_common_time = 0.0;
  bool finite = true;      // false if any compared value was NaN/Inf
};

// Rows are matched by identical time stamps (both runs write the same output
// grid, computed the same way; time-event rows coincide too).  Rows present in
// only one run (state events located at slightly different times) are skipped.
ErrorMetrics compare_to_reference(const std::vector<Sample>& run, const std::vector<Sample>& ref);

// | |q| − 1 | of the quaternion Shepperd's formula gives for a 3×3 matrix,
// before normalisation (0 for a rotation; grows with the drift of R).
double quaternion_norm_defect(const Mat3& R);

struct OrderFit {
  double order = 0.0;        // least-squares slope of log(error) over log(h)
  int points = 0;            // how many (h, error) pairs were in the fit
  double h_min = 0.0, h_max = 0.0;
  bool valid = false;        // at least 2 points in the asymptotic range
};

// The asymptotic range: errors above `floor_factor` × the reference
// uncertainty (so round-off and the reference do not flatten the slope) and
// below `ceiling` (so the pre-asymptotic regime does not bend it).
OrderFit fit_observed_order(const std::vector<double>& h, const std::vector<double>& error,
                            double reference_uncertainty, double floor_factor = 10.0,
                            double ceiling = 1.0);

// Least-squares slope of y over x (no filtering).
double least_squares_slope(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace quadbench
