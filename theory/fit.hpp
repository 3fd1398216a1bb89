// Weighted nonlinear least squares over GSL's trust-region solver (gsl_multifit_nlinear, Levenberg-
// Marquardt), with the parameter covariance, chi^2 per degree of freedom, AIC/BIC and the
// leave-one-out prediction error, so model forms can be compared side by side.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace granflow::theory {

// Data the fit cannot determine the parameters from; the message says why.
class FitRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Model {
  std::string name;
  std::vector<std::string> parameter_names;
  std::function<double(double x, const std::vector<double>& p)> value;
  // d value / d p_k; empty: finite differences (GSL's).
  std::function<void(double x, const std::vector<double>& p, std::vector<double>& grad)> gradient;
};

// "line L" when the points' file lines are known, else "data row k" (1-based): how a message
// names point i.
std::string point_label(const std::vector<std::size_t>& lines, std::size_t i);

struct FitResult {
  std::string model;
  std::vector<std::string> names;
  // standard errors; infinite for a parameter the data do not determine (see fit.cpp)
  std::vector<double> values, errors;
  std::vector<std::vector<double>> correlation;
  double chi2 = 0, chi2_per_dof = 0;
  int dof = 0;
  bool weighted = false;          // sigmas given: covariance not rescaled by chi^2/dof
  std::vector<double> residuals;  // y - model, in data units
  double aic = 0, bic = 0;        // from chi^2 (weighted) or n ln(RSS/n) (unweighted)
  double loo_rms = 0;             // rms of leave-one-out prediction errors, data units (0: off)
  int iterations = 0;
};

// The leave-one-out prediction error of point i is y_i minus the model fitted without it.
//   linearised: e_i / (1 - h_ii), h_ii = j_i^T (J^T J)^-1 j_i the leverage at the fit (j_i the
//     weighted gradient of point i): one fit for all n, exact for a model linear in its
//     parameters, within a few per cent here for Beverloo-type forms (tests/test_theory.cpp).
//   refit: n more fits (the definition; 1e4 rows take minutes).
enum class LeaveOneOut { off, linearised, refit };

struct FitOptions {
  LeaveOneOut leave_one_out = LeaveOneOut::linearised;
  int max_iterations = 500;
};

// sigma empty: unweighted, errors scaled by sqrt(chi^2/dof).
FitResult fit(const Model& m, const std::vector<double>& x, const std::vector<double>& y,
              const std::vector<double>& sigma, std::vector<double> start,
              const FitOptions& opt = {});

}  // namespace granflow::theory
