// Scripted UI actions for headless runs and tests (--script FILE). One command per line, run in
// order, at most one per frame (waits hold the script until their condition holds):
//   open PATH | open-volume FILE | open-images DIR | new | save [PATH] | close
//   answer save|discard|cancel
//   recover-autosave | decline-autosave
//   set KEY VALUE        keys: cell_size, channel_mode (joint-rgba|per-channel), alpha (keep|drop), storage
//   (fp16|fp32),
//                        budget.mode (fixed-k|explained-variance|bytes|target-psnr), budget.fixed_k,
//                        budget.explained_variance, budget.max_k, budget.bytes, budget.target_psnr,
//                        budget.score_step (auto|S), budget.rd_max_k, view_set.azimuth_count,
//                        view_set.elevation_count, view_set.hemisphere (0|1), image.width,
//                        image.height, seams.mode (off|band|whole), tf.preset NAME,
//                        preview.azimuth, preview.elevation, preview.zoom, view N, tf.selected,
//                        tf.opacity_axis,
//                        compare.zoom, compare.smoothing (0|1), chart.codec_views, analysis.stride,
//                        autosave_seconds
//   load-compare-csv PATH  overlay a compare.csv (eigenpack report --compare) on the chart
//   tf-point INDEX VALUE OPACITY   move a control point as a drag does
//   tf-add VALUE OPACITY | tf-remove INDEX
//   panel preview|tf|estimates|compare|bake
//   bake | cancel-bake | wait-bake [TIMEOUT_S]
//   wait-idle [TIMEOUT_S] | wait-frames N | wait-seconds S | wait-autosave [TIMEOUT_S]
//   screenshot PATH | dump-state PATH | reset-frame-stats | kill-self (SIGKILL, as a crash) | quit
// '#' starts a comment. An unknown command or a failed one stops the script with exit code 2.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace eigenpack::studio {

struct App;

struct ScriptRunner {
    std::vector<std::string> lines;
    size_t next = 0;
    double waitUntil = -1; // wait-seconds / timeouts (App::now)
    int waitFrames = 0;
    std::string waiting;            // the wait command in progress, "" when none
    std::filesystem::path waitPath; // open-images: the folder being loaded
    int exitCode = 0;

    void load(const std::filesystem::path& file); // throws Error naming the file
    bool active() const { return next < lines.size() || !waiting.empty(); }
    // Runs the next command(s) of this frame.
    void step(App& app);

  private:
    bool runLine(App& app, const std::string& line); // false: wait (keep the line)
    void fail(App& app, const std::string& message);
};

} // namespace eigenpack::studio
