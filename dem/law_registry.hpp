// Every contact law a scene can name, one row each: its name, the scene keys it reads, whether
// it keeps per-contact history, and the factory that makes it from a scene. The scene's key
// table takes its choices and their help from here; run_scene, check-stability, convergence,
// bench and the LAMMPS export get their laws from make_normal / make_tangential. A name that is
// not in the table is an error everywhere, never a fallback.
#pragma once

#include <string>
#include <variant>
#include <vector>

#include "dem/contact_laws.hpp"
#include "dem/scene.hpp"

namespace granflow {

using NormalLaw = std::variant<KuwabaraKonoNormal, HertzNormal, LinearNormal>;
using TangentialLaw = std::variant<NoTangential, ViscousCoulombTangential, CundallStrackTangential>;

struct NormalLawRow {
  const char* name;
  const char* formula;            // for --help
  std::vector<const char*> keys;  // the scene keys it reads
  NormalLaw (*make)(const Scene&);
};

struct TangentialLawRow {
  const char* name;
  const char* formula;
  std::vector<const char*> keys;
  bool has_history;     // the law type's own has_history
  const char* history;  // what it keeps per contact ("" when nothing)
  TangentialLaw (*make)(const Scene&);
};

const std::vector<NormalLawRow>& normal_laws();
const std::vector<TangentialLawRow>& tangential_laws();

// The names, in table order (the scene key's choices).
std::vector<std::string> normal_law_names();
std::vector<std::string> tangential_law_names();
// "name: formula; name: formula" (the scene key's help).
std::string normal_law_help();
std::string tangential_law_help();

// The scene's laws. Throws SceneError naming the key and the allowed names for a name not in
// the table. A tangential law that can do no work (mu = 0, or viscous_coulomb with kappa_t = 0)
// is NoTangential: the scene pays only for what it uses.
NormalLaw make_normal(const Scene& s);
TangentialLaw make_tangential(const Scene& s);

}  // namespace granflow
