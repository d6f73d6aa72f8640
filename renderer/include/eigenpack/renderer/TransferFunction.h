// A 1D transfer function: normalised density in [0, 1] -> linear RGB colour + opacity.
//
// Opacity convention: a point's `a` is the opacity of a homogeneous slab `referenceStep` world
// units thick (world units: the volume's longest side is 1, see Volume.h). The ray caster turns
// it into an opacity for its own sample spacing `step` with the power law
//     alpha_sample = 1 - (1 - a)^(step / referenceStep),
// i.e. extinction sigma = -ln(1 - a) / referenceStep and alpha_sample = 1 - exp(-sigma * step),
// so renders do not depend on the step size. The default referenceStep, 1/256, is one voxel of a
// 256-voxel-long volume (the engine data set), which is how VTK's "scalar opacity unit distance"
// of 1 voxel reads on that volume. Colours are emission colours (not premultiplied).
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string_view>
#include <vector>

namespace eigenpack {

struct TfPoint {
    float value = 0;           // normalised density in [0, 1]
    float r = 0, g = 0, b = 0; // linear RGB in [0, 1]
    float a = 0;               // opacity in [0, 1] per referenceStep world units (see above)
};

enum class TfPreset { CtSkin, CtBone, Mri, Ramp };

// The presets' names as written in JSON / on the command line: "ct-skin", "ct-bone", "mri", "ramp".
const char* toString(TfPreset p);
// Accepts the names above (case-insensitive) and the enum spellings ("CtSkin", ...).
std::optional<TfPreset> tfPresetFromName(std::string_view name);

class TransferFunction {
  public:
    static constexpr float kDefaultReferenceStep = 1.0f / 256.0f;

    TransferFunction(); // TfPreset::Ramp
    // Points are sorted by value (stable: equal values keep their order and make a step).
    // Throws Error when empty or when a value, colour or opacity is outside [0, 1] or not finite.
    explicit TransferFunction(std::vector<TfPoint> points, float referenceStep = kDefaultReferenceStep);

    const std::vector<TfPoint>& points() const { return mPoints; }
    // Piecewise linear in value, clamped to the first / last point outside their range.
    TfPoint evaluate(float value) const;

    // {"referenceStep": s, "points": [{"value": v, "rgb": [r, g, b], "alpha": a}, ...]}
    nlohmann::json toJson() const;
    // Throws Error naming the problem on malformed input (also {"preset": "ct-skin"} is accepted).
    static TransferFunction fromJson(const nlohmann::json& j);

    static TransferFunction preset(TfPreset p);

    // World units (longest volume side = 1) of the slab whose opacity the points' `a` gives; > 0.
    float referenceStep = kDefaultReferenceStep;

  private:
    std::vector<TfPoint> mPoints;
};

} // namespace eigenpack
