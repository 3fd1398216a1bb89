#pragma once

namespace granflow::app {
int cmd_run(int argc, char** argv);
int cmd_bench(int argc, char** argv);
int cmd_fit(int argc, char** argv);
int cmd_fit_pile(int argc, char** argv);
int cmd_fit_pile_exits(int argc, char** argv);
int cmd_cg(int argc, char** argv);
int cmd_convergence(int argc, char** argv);
int cmd_check_stability(int argc, char** argv);
int cmd_predict(int argc, char** argv);
int cmd_sweep(int argc, char** argv);
int cmd_critical(int argc, char** argv);
int cmd_study(int argc, char** argv);
int cmd_export(int argc, char** argv);
}  // namespace granflow::app
