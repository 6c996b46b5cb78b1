// mmm-cluster: clusters a library's live frontier facets (paper III-C), incrementally: only the
// frontiers not yet in a cluster, with the clusters next to them, are clustered again.
#include <chrono>
#include <cmath>

#include "core/error.hpp"
#include "core/file_io.hpp"
#include "core/tool.hpp"
#include "formats/records.hpp"
#include "frontier/environment_library.hpp"
#include "sfi/super_frontier_information.hpp"

int main(int argc, char** argv) {
  mmm::Tool tool("mmm-cluster", "Cluster a library's frontier facets (paper III-C): spectral clustering of a "
                                "k-nearest-neighbour similarity graph, split to the limits; incremental.");
  std::string input, output, solver_name = "auto";
  mmm::sfi::ClusteringOptions o;
  bool full = false;
  auto& cli = tool.cli();
  cli.add_option("input", input, "The library (- for stdin)")->required();
  cli.add_option("-o,--output", output, "Output library (may name the input; - for stdout)")->required();
  cli.add_option("--k", o.k, "Neighbours per facet in the similarity graph")->capture_default_str();
  cli.add_option("--sigma", o.sigma, "Gaussian kernel width sigma (weight exp(-s^2 / 2 sigma^2))")->capture_default_str();
  cli.add_option("--w-tangential", o.w_tangential, "Weight of d_t = |(c_i - c_j) . n_j|, per metre")->capture_default_str();
  cli.add_option("--w-normal", o.w_normal, "Weight of d_n = |(c_i - c_j) x n_j|, per metre")->capture_default_str();
  cli.add_option("--w-normal-diff", o.w_normal_diff, "Weight of delta_n = |n_i - n_j| / 2")->capture_default_str();
  cli.add_option("--max-extent", o.max_extent, "Largest distance from a facet centre to its cluster centre, metres")
      ->capture_default_str();
  cli.add_option("--max-normal-spread", o.max_normal_spread,
                 "Largest angle between a facet normal and its cluster normal, degrees")
      ->capture_default_str();
  cli.add_flag("--full", full, "Cluster every frontier anew (new ids), not only what changed");
  cli.add_option("--eigensolver", solver_name, "auto (dense for small components, else CHOLMOD shift-invert), dense, "
                                               "spectra or shift-invert")
      ->check(mmm::IsMember({"auto", "dense", "spectra", "shift-invert"}))
      ->capture_default_str();
  return tool.run(
      argc, argv,
      [&] {
        if (o.k < 1 || o.k > 100) throw mmm::UsageError("--k must be in [1, 100]");
        auto finite = [](float v) { return std::isfinite(v); };
        if (!finite(o.sigma) || o.sigma < 1e-6f || o.sigma > 1e6f) throw mmm::UsageError("--sigma must be in [1e-6, 1e6]");
        for (auto [v, name] : {std::pair{o.w_tangential, "--w-tangential"}, {o.w_normal, "--w-normal"},
                               {o.w_normal_diff, "--w-normal-diff"}})
          if (!finite(v) || v < 0 || v > 1e6f) throw mmm::UsageError(std::string(name) + " must be in [0, 1e6]");
        if (!finite(o.max_extent) || o.max_extent < 1e-6f || o.max_extent > 1e6f)
          throw mmm::UsageError("--max-extent must be in [1e-6, 1e6] metres");
        if (!finite(o.max_normal_spread) || o.max_normal_spread < 1e-6f || o.max_normal_spread > 180)
          throw mmm::UsageError("--max-normal-spread must be in (0, 180] degrees");
      },
      [&] {
        auto t0 = std::chrono::steady_clock::now();
        mmm::formats::LibraryFile file = mmm::formats::loadLibraryFile(input);
        const std::string name = mmm::isStdio(input) ? "<stdin>" : input;
        tool.addInput(name);
        if (!file.has_frontiers) {
          // Frontiers never computed (no FRNT): compute them as mmm-frontier would.
          file = mmm::frontier::EnvironmentLibrary::fromFile(std::move(file), name).toFile();
        }
        if (full) file.sfi = {};
        tool.setTiming("library_load", mmm::msSince(t0));

        t0 = std::chrono::steady_clock::now();
        const auto solver = solver_name == "dense"          ? mmm::sfi::Eigensolver::dense
                            : solver_name == "spectra"      ? mmm::sfi::Eigensolver::spectra
                            : solver_name == "shift-invert" ? mmm::sfi::Eigensolver::shift_invert
                                                            : mmm::sfi::Eigensolver::automatic;
        const bool had_clusters = file.sfi.has_clusters;
        const auto u = mmm::sfi::updateClusters(file.sfi, file.frontiers, o, solver);
        tool.setTiming("cluster", mmm::msSince(t0));

        t0 = std::chrono::steady_clock::now();
        mmm::writeOutput(output, mmm::formats::writeLibraryFile(file));
        tool.setTiming("write", mmm::msSince(t0));
        tool.summary()["full"] = u.full;
        if (had_clusters && u.full && !full) tool.warn("the library was clustered with other parameters: clustered anew");
        tool.setCount("frontiers", file.frontiers.size());
        tool.setCount("clusters", file.sfi.clusters.size());
        tool.setCount("reclustered", u.reclustered);
        tool.setCount("clusters_kept", u.kept + u.kept_ids);
        tool.setCount("clusters_new", u.created);
        tool.setCount("components", u.stats.components);
        tool.setCount("eigensolves", u.stats.eigensolves);
        tool.setCount("geometric_cuts", u.stats.geometric_cuts);
        tool.setCount("viewpoints", file.sfi.viewpoints.size());
      });
}
