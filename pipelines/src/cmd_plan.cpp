// raygrasp plan MESH: the ray-cast planner (Borst, Fischer & Hirzinger 1999) on a mesh file.
#include <unistd.h>

#include <iostream>
#include <memory>

#include "commands.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/pipelines/plan_flow.hpp"

namespace raygrasp::cli {

void addPlanCommand(CLI::App& app, Action& action) {
  auto* sub = app.add_subcommand(
      "plan",
      "Plan precision grasps on a mesh (OBJ, PLY, STL, OFF; metres): ray-cast candidates, finger-spread / "
      "support / hand-collision filters, robust contact placement and the best of n by Ferrari-Canny quality. "
      "Writes JSON (best first); exit 1 when no candidate survives.");
  auto mesh = std::make_shared<std::string>();
  auto opts = std::make_shared<PlanFlowOptions>();
  opts->planner.threads = 0;  // the command line uses every core by default; the result is the same
  sub->add_option("MESH", *mesh, "object mesh file (metres, z up)")->required();
  addPlanFlowOptions(*sub, *opts);
  sub->add_option("--out", opts->out_path, "write the grasps JSON here (atomically) instead of stdout");
  sub->add_option("--render", opts->render_path, "write a PNG picture of the best grasps (object, cones, hand)");
  sub->add_option("--scene-ply", opts->scene_ply_path,
                  "write a PLY scene of the best grasps (object, hands, contacts, friction cones; MeshLab/Open3D)");
  sub->callback([&action, mesh, opts] {
    action = [mesh, opts]() -> int {
      const PlanFlowResult r = runPlanFlow(*mesh, *opts);
      if (opts->out_path.empty()) std::cout << r.output.dump(2) << "\n";
      if (r.exit_status != 0) {
        std::cerr << "raygrasp plan: " << r.reason << "\n";
      } else if (isatty(STDERR_FILENO)) {
        const auto& best = r.output["grasps"][0]["quality"];
        std::cerr << "raygrasp plan: " << r.output["grasps"].size() << " grasps, best "
                  << r.output["measure"].get<std::string>() << " = " << best["value"].get<double>() << "\n";
      }
      return r.exit_status;
    };
  });
}

}  // namespace raygrasp::cli
