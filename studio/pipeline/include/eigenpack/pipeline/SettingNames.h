// The names of the settings' enums, defined once: the project file (Project.cpp), the CLI's
// flags (studio/cli) and the studio's scripts (ScriptRunner) all read and write these tables.
// Renaming one breaks older project files: add a name, never change one.
#pragma once

#include "eigenpack/core/Budget.h"
#include "eigenpack/pipeline/Project.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/PackModel.h"

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace eigenpack {

template <class Value> struct SettingName {
    const char* name;
    Value value;
};

inline constexpr SettingName<ChannelMode> kChannelModeNames[] = {{"joint-rgba", ChannelMode::JointRgba},
                                                                 {"per-channel", ChannelMode::PerChannel}};
inline constexpr SettingName<StorageType> kStorageNames[] = {{"fp16", StorageType::Float16},
                                                             {"fp32", StorageType::Float32}};
inline constexpr SettingName<BudgetMode> kBudgetModeNames[] = {
    {"fixed-k", BudgetMode::FixedK}, {"explained-variance", BudgetMode::ExplainedVariance}};
// BakeSettings::dropAlpha / separateAlpha (alphaMode, core/Bake.h).
inline constexpr SettingName<AlphaMode> kAlphaNames[] = {
    {"keep", AlphaMode::Keep}, {"drop", AlphaMode::Drop}, {"separate", AlphaMode::Separate}};
inline constexpr SettingName<RdBudgetMode> kRdBudgetModeNames[] = {
    {"off", RdBudgetMode::Off}, {"bytes", RdBudgetMode::Bytes}, {"target-psnr", RdBudgetMode::TargetPsnr}};

// The name of `value` in `names` ("?" when it has none).
template <class Value, size_t N> const char* settingName(const SettingName<Value> (&names)[N], Value value) {
    for (const SettingName<Value>& n : names)
        if (n.value == value) return n.name;
    return "?";
}

template <class Value, size_t N>
std::optional<Value> settingFromName(const SettingName<Value> (&names)[N], std::string_view name) {
    for (const SettingName<Value>& n : names)
        if (name == n.name) return n.value;
    return std::nullopt;
}

// Every name, in table order (for CLI11's IsMember and messages).
template <class Value, size_t N> std::vector<std::string> settingNames(const SettingName<Value> (&names)[N]) {
    std::vector<std::string> out;
    for (const SettingName<Value>& n : names)
        out.push_back(n.name);
    return out;
}

// The value named `name`; throws Error("'<what>' is '<name>'; expected one of: a, b").
template <class Value, size_t N>
Value parseSetting(const SettingName<Value> (&names)[N], std::string_view name, std::string_view what) {
    if (const std::optional<Value> v = settingFromName(names, name)) return *v;
    std::string choices;
    for (const SettingName<Value>& n : names)
        choices.append(choices.empty() ? "" : ", ").append(n.name);
    throw Error("'" + std::string(what) + "' is '" + std::string(name) + "'; expected one of: " + choices);
}

} // namespace eigenpack
