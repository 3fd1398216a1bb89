#include "dem/law_registry.hpp"

namespace granflow {

namespace {

template <class Law>
TangentialLawRow tangential_row(const char* formula, std::vector<const char*> keys,
                                const char* history, TangentialLaw (*make)(const Scene&)) {
  return {Law::name, formula, std::move(keys), Law::has_history, history, make};
}

template <class Row>
std::string joined_names(const std::vector<Row>& rows) {
  std::string t;
  for (const auto& r : rows) t += (t.empty() ? "" : ", ") + std::string(r.name);
  return t;
}

}  // namespace

const std::vector<NormalLawRow>& normal_laws() {
  static const std::vector<NormalLawRow> rows{
      {KuwabaraKonoNormal::name,
       "max(0, k_n xi^1.5 + kappa_n xi^0.5 dxi/dt)",
       {"contact.k_n", "contact.kappa_n"},
       [](const Scene& s) -> NormalLaw {
         return KuwabaraKonoNormal{s.k_n, s.kappa_n};
       }},
      {HertzNormal::name,
       "k_n xi^1.5",
       {"contact.k_n"},
       [](const Scene& s) -> NormalLaw { return HertzNormal{s.k_n}; }},
      {LinearNormal::name,
       "max(0, linear_k_n xi + linear_gamma_n dxi/dt)",
       {"contact.linear_k_n", "contact.linear_gamma_n"},
       [](const Scene& s) -> NormalLaw {
         return LinearNormal{s.linear_k_n, s.linear_gamma_n};
       }},
  };
  return rows;
}

const std::vector<TangentialLawRow>& tangential_laws() {
  static const std::vector<TangentialLawRow> rows{
      tangential_row<ViscousCoulombTangential>("|F_t| = min(kappa_t |v_t|, mu F_n), no history",
                                               {"contact.kappa_t", "contact.mu"}, "",
                                               [](const Scene& s) -> TangentialLaw {
                                                 return ViscousCoulombTangential{s.kappa_t, s.mu};
                                               }),
      tangential_row<NoTangential>("no tangential force", {}, "",
                                   [](const Scene&) -> TangentialLaw { return NoTangential{}; }),
      tangential_row<CundallStrackTangential>(
          "spring k_t with history, dashpot gamma_t, Coulomb cap",
          {"contact.k_t", "contact.gamma_t", "contact.mu"},
          "the tangential spring's elongation, D doubles per contact",
          [](const Scene& s) -> TangentialLaw {
            return CundallStrackTangential{s.k_t, s.gamma_t, s.mu};
          }),
  };
  return rows;
}

namespace {
template <class Row>
std::vector<std::string> names_of(const std::vector<Row>& rows) {
  std::vector<std::string> n;
  for (const auto& r : rows) n.emplace_back(r.name);
  return n;
}
}  // namespace

std::vector<std::string> normal_law_names() {
  return names_of(normal_laws());
}
std::vector<std::string> tangential_law_names() {
  return names_of(tangential_laws());
}

namespace {

// "name (its keys[; keeps ...]): formula"
template <class Row>
std::string law_help(const Row& r, const char* history) {
  std::string keys;
  for (const char* k : r.keys) keys += (keys.empty() ? "" : ", ") + std::string(k);
  if (history[0]) keys += (keys.empty() ? "keeps " : "; keeps ") + std::string(history);
  return std::string(r.name) + (keys.empty() ? "" : " (" + keys + ")") + ": " + r.formula;
}

}  // namespace

std::string normal_law_help() {
  std::string t;
  for (const auto& r : normal_laws()) t += (t.empty() ? "" : "; ") + law_help(r, "");
  return t;
}

std::string tangential_law_help() {
  std::string t;
  for (const auto& r : tangential_laws()) t += (t.empty() ? "" : "; ") + law_help(r, r.history);
  return t;
}

NormalLaw make_normal(const Scene& s) {
  for (const auto& r : normal_laws())
    if (s.normal_law == r.name) return r.make(s);
  throw SceneError("key 'contact.normal_law' = '" + s.normal_law +
                   "' is not a law granflow has; allowed: " + joined_names(normal_laws()));
}

TangentialLaw make_tangential(const Scene& s) {
  for (const auto& r : tangential_laws()) {
    if (s.tangential_law != r.name) continue;
    TangentialLaw law = r.make(s);
    // Friction that can do no work compiles to no code.
    if (s.mu == 0.0) return NoTangential{};
    if (const auto* vc = std::get_if<ViscousCoulombTangential>(&law); vc && vc->kappa_t == 0.0)
      return NoTangential{};
    return law;
  }
  throw SceneError("key 'contact.tangential_law' = '" + s.tangential_law +
                   "' is not a law granflow has; allowed: " + joined_names(tangential_laws()));
}

}  // namespace granflow
