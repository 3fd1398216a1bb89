// Particles as a struct of arrays, so the force and integration loops stream memory.
#pragma once

#include <cstdint>
#include <vector>

#include "dem/vec.hpp"

namespace granflow {

template <int D>
struct Particles {
  std::vector<Vec<D>> x;            // position, m
  std::vector<Vec<D>> v;            // velocity, m/s
  std::vector<Vec<D>> f;            // force, N
  std::vector<Spin<D>> w;           // angular velocity, rad/s
  std::vector<Spin<D>> tau;         // torque, N m
  std::vector<double> radius;       // m
  std::vector<double> inv_mass;     // 1/kg
  std::vector<double> inv_inertia;  // 1/(kg m^2)
  std::vector<std::int64_t> id;

  std::size_t size() const { return x.size(); }

  void add(const Vec<D>& pos, const Vec<D>& vel, double r, double mass, double inertia,
           std::int64_t ident) {
    x.push_back(pos);
    v.push_back(vel);
    f.push_back(Vec<D>::Zero());
    w.push_back(zero_spin<D>());
    tau.push_back(zero_spin<D>());
    radius.push_back(r);
    inv_mass.push_back(1.0 / mass);
    inv_inertia.push_back(1.0 / inertia);
    id.push_back(ident);
  }

  // O(1) removal; the last particle takes slot i, so indices are not stable across removals.
  void swap_remove(std::size_t i) {
    const std::size_t last = size() - 1;
    if (i != last) {
      x[i] = x[last];
      v[i] = v[last];
      f[i] = f[last];
      w[i] = w[last];
      tau[i] = tau[last];
      radius[i] = radius[last];
      inv_mass[i] = inv_mass[last];
      inv_inertia[i] = inv_inertia[last];
      id[i] = id[last];
    }
    x.pop_back();
    v.pop_back();
    f.pop_back();
    w.pop_back();
    tau.pop_back();
    radius.pop_back();
    inv_mass.pop_back();
    inv_inertia.pop_back();
    id.pop_back();
  }

  // new slot k takes old slot order[k].
  void permute(const std::vector<std::uint32_t>& order) {
    apply(x, order);
    apply(v, order);
    apply(f, order);
    apply(w, order);
    apply(tau, order);
    apply(radius, order);
    apply(inv_mass, order);
    apply(inv_inertia, order);
    apply(id, order);
  }

 private:
  template <typename T>
  static void apply(std::vector<T>& a, const std::vector<std::uint32_t>& order) {
    std::vector<T> out(a.size());
    for (std::size_t k = 0; k < order.size(); ++k) out[k] = a[order[k]];
    a.swap(out);
  }
};

}  // namespace granflow
