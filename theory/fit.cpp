#include "theory/fit.hpp"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>

#include <cmath>
#include <limits>
#include <memory>

namespace granflow::theory {

std::string point_label(const std::vector<std::size_t>& lines, std::size_t i) {
  return i < lines.size() ? "line " + std::to_string(lines[i])
                          : "data row " + std::to_string(i + 1);
}

namespace {

struct Data {
  const Model* model;
  const std::vector<double>* x;
  const std::vector<double>* y;
  const std::vector<double>* sigma;
  std::vector<double> p, grad;
};

std::vector<double> to_vector(const gsl_vector* v) {
  std::vector<double> out(v->size);
  for (std::size_t k = 0; k < v->size; ++k) out[k] = gsl_vector_get(v, k);
  return out;
}

int residual_f(const gsl_vector* p, void* ctx, gsl_vector* r) {
  auto* d = static_cast<Data*>(ctx);
  d->p = to_vector(p);
  for (std::size_t i = 0; i < d->x->size(); ++i) {
    const double s = d->sigma->empty() ? 1.0 : (*d->sigma)[i];
    const double v = d->model->value((*d->x)[i], d->p);
    if (!std::isfinite(v)) return GSL_EDOM;
    gsl_vector_set(r, i, (v - (*d->y)[i]) / s);
  }
  return GSL_SUCCESS;
}

int residual_df(const gsl_vector* p, void* ctx, gsl_matrix* J) {
  auto* d = static_cast<Data*>(ctx);
  d->p = to_vector(p);
  d->grad.assign(d->p.size(), 0.0);
  for (std::size_t i = 0; i < d->x->size(); ++i) {
    const double s = d->sigma->empty() ? 1.0 : (*d->sigma)[i];
    d->model->gradient((*d->x)[i], d->p, d->grad);
    for (std::size_t k = 0; k < d->p.size(); ++k) gsl_matrix_set(J, i, k, d->grad[k] / s);
  }
  return GSL_SUCCESS;
}

struct Core {
  std::vector<double> values;
  std::vector<std::vector<double>> covariance;
  double chi2;
  int iterations;
};

Core solve(const Model& m, const std::vector<double>& x, const std::vector<double>& y,
           const std::vector<double>& sigma, const std::vector<double>& start, int max_iter) {
  const std::size_t n = x.size(), np = start.size();
  Data data{&m, &x, &y, &sigma, {}, {}};
  gsl_multifit_nlinear_fdf fdf;
  fdf.f = residual_f;
  fdf.df = m.gradient ? residual_df : nullptr;
  fdf.fvv = nullptr;
  fdf.n = n;
  fdf.p = np;
  fdf.params = &data;
  gsl_multifit_nlinear_parameters params = gsl_multifit_nlinear_default_parameters();
  std::unique_ptr<gsl_multifit_nlinear_workspace, void (*)(gsl_multifit_nlinear_workspace*)> w(
      gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &params, n, np),
      gsl_multifit_nlinear_free);
  gsl_vector_view p0 = gsl_vector_view_array(const_cast<double*>(start.data()), np);
  gsl_error_handler_t* old = gsl_set_error_handler_off();
  int status = gsl_multifit_nlinear_init(&p0.vector, &fdf, w.get());
  int info = 0;
  if (status == GSL_SUCCESS)
    status = gsl_multifit_nlinear_driver(static_cast<std::size_t>(max_iter), 1e-15, 1e-15, 1e-15,
                                         nullptr, nullptr, &info, w.get());
  gsl_set_error_handler(old);
  if (status != GSL_SUCCESS && status != GSL_EMAXITER)
    throw FitRefused(std::string("the fit did not converge: ") + gsl_strerror(status));
  Core c;
  c.values = to_vector(gsl_multifit_nlinear_position(w.get()));
  const gsl_vector* r = gsl_multifit_nlinear_residual(w.get());
  gsl_blas_ddot(r, r, &c.chi2);
  c.iterations = static_cast<int>(gsl_multifit_nlinear_niter(w.get()));
  gsl_matrix* cov = gsl_matrix_alloc(np, np);
  gsl_multifit_nlinear_covar(gsl_multifit_nlinear_jac(w.get()), 0.0, cov);
  c.covariance.assign(np, std::vector<double>(np));
  for (std::size_t a = 0; a < np; ++a)
    for (std::size_t b = 0; b < np; ++b) c.covariance[a][b] = gsl_matrix_get(cov, a, b);
  gsl_matrix_free(cov);
  return c;
}

// d value / d p at x: the model's own gradient, or central differences.
void gradient_at(const Model& m, double x, const std::vector<double>& p, std::vector<double>& g) {
  g.assign(p.size(), 0.0);
  if (m.gradient) {
    m.gradient(x, p, g);
    return;
  }
  std::vector<double> q = p;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double h = 1e-6 * std::max(std::abs(p[k]), 1e-12);
    q[k] = p[k] + h;
    const double up = m.value(x, q);
    q[k] = p[k] - h;
    const double down = m.value(x, q);
    q[k] = p[k];
    g[k] = (up - down) / (2 * h);
  }
}

}  // namespace

FitResult fit(const Model& m, const std::vector<double>& x, const std::vector<double>& y,
              const std::vector<double>& sigma, std::vector<double> start, const FitOptions& opt) {
  const std::size_t n = x.size(), np = start.size();
  if (y.size() != n || (!sigma.empty() && sigma.size() != n))
    throw FitRefused("x, y and sigma have different lengths");
  if (n <= np)
    throw FitRefused("too few points: " + std::to_string(n) + " for " + std::to_string(np) +
                     " parameters (need at least " + std::to_string(np + 1) + ")");
  for (double s : sigma)
    if (!(s > 0)) throw FitRefused("every sigma must be positive");
  const Core c = solve(m, x, y, sigma, start, opt.max_iterations);
  FitResult r;
  r.model = m.name;
  r.names = m.parameter_names;
  r.values = c.values;
  r.chi2 = c.chi2;
  r.dof = static_cast<int>(n - np);
  r.chi2_per_dof = c.chi2 / r.dof;
  r.weighted = !sigma.empty();
  r.iterations = c.iterations;
  const double scale = r.weighted ? 1.0 : r.chi2_per_dof;
  r.errors.resize(np);
  // GSL's covariance zeroes the row and column of a parameter whose Jacobian column depends on
  // the others' (gsl_multifit_nlinear_covar): the data do not determine it, so its error is
  // infinite, not zero, and it is uncorrelated with the rest (a 0/0 would make every error
  // propagated through it NaN).
  auto determined = [&](std::size_t a) { return c.covariance[a][a] > 0; };
  for (std::size_t a = 0; a < np; ++a)
    r.errors[a] = determined(a) ? std::sqrt(c.covariance[a][a] * scale)
                                : std::numeric_limits<double>::infinity();
  r.correlation.assign(np, std::vector<double>(np));
  for (std::size_t a = 0; a < np; ++a)
    for (std::size_t b = 0; b < np; ++b)
      r.correlation[a][b] =
          determined(a) && determined(b)
              ? c.covariance[a][b] / std::sqrt(c.covariance[a][a] * c.covariance[b][b])
              : (a == b ? 1.0 : 0.0);
  double rss = 0;
  r.residuals.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    r.residuals[i] = y[i] - m.value(x[i], r.values);
    rss += r.residuals[i] * r.residuals[i];
  }
  const double k = static_cast<double>(np), nn = static_cast<double>(n);
  const double base = r.weighted ? r.chi2 : nn * std::log(std::max(rss, 1e-300) / nn);
  r.aic = base + 2 * k;
  r.bic = base + k * std::log(nn);
  if (opt.leave_one_out == LeaveOneOut::refit && n > np + 1) {
    double s2 = 0;
    for (std::size_t i = 0; i < n; ++i) {
      std::vector<double> xs, ys, ss;
      for (std::size_t j = 0; j < n; ++j) {
        if (j == i) continue;
        xs.push_back(x[j]);
        ys.push_back(y[j]);
        if (!sigma.empty()) ss.push_back(sigma[j]);
      }
      const Core ci = solve(m, xs, ys, ss, r.values, opt.max_iterations);
      const double e = y[i] - m.value(x[i], ci.values);
      s2 += e * e;
    }
    r.loo_rms = std::sqrt(s2 / nn);
  } else if (opt.leave_one_out == LeaveOneOut::linearised && n > np + 1) {
    double s2 = 0;
    std::vector<double> g(np);
    for (std::size_t i = 0; i < n; ++i) {
      gradient_at(m, x[i], r.values, g);
      const double w = sigma.empty() ? 1.0 : 1.0 / (sigma[i] * sigma[i]);
      double h = 0;
      for (std::size_t a = 0; a < np; ++a)
        for (std::size_t b = 0; b < np; ++b) h += g[a] * c.covariance[a][b] * g[b];
      h *= w;
      // A point of leverage 1 fixes a parameter alone: without it the fit is undetermined.
      const double e = r.residuals[i] / std::max(1.0 - h, 1e-12);
      s2 += e * e;
    }
    r.loo_rms = std::sqrt(s2 / nn);
  }
  return r;
}

}  // namespace granflow::theory
