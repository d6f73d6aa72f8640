// Integers read from input JSON (projects, view sets, image-set manifests, layout files, volume
// sidecars): the one place that checks a value's type and range before converting it. nlohmann's
// get<int>() / value(key, int) convert a JSON float with static_cast, which is undefined behaviour
// when it is out of range ("version": 1e300) and silently truncates 2.5; these refuse both.
//
//   int w = jsonInt<int>(image, "width", 1, 16384, "image.width");            // required
//   int n = jsonIntOr<int>(viewSet, "azimuth_count", 12, 1, 100000, "...");   // optional
//
// A JSON integer (signed or unsigned) in [lo, hi] is accepted; anything else throws eigenpack::Error:
// a float (even 3.0), a string, a bool or null "'<name>' must be an integer, got <the JSON text>",
// an integer outside [lo, hi] "'<name>' must be an integer in [lo, hi], got ...". The error carries no file:
// the readers that call these add it (they catch Error without a file and rethrow it with theirs).
#pragma once

#include "eigenpack/player/Error.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>

namespace eigenpack {

template <class T> T jsonInt(const nlohmann::json& value, T lo, T hi, const std::string& name) {
    static_assert(std::is_integral_v<T> && !std::is_same_v<T, bool>);
    auto fail = [&]() -> T {
        std::string text = value.dump();
        if (text.size() > 40) text = text.substr(0, 37) + "...";
        if (!value.is_number_integer()) throw Error("'" + name + "' must be an integer, got " + text);
        throw Error("'" + name + "' must be an integer in [" + std::to_string(lo) + ", " +
                    std::to_string(hi) + "], got " + text);
    };
    if (value.is_number_unsigned()) {
        const uint64_t v = value.get_ref<const nlohmann::json::number_unsigned_t&>();
        if (hi < 0 || v > uint64_t(hi)) return fail();
        if (lo > 0 && v < uint64_t(lo)) return fail();
        return T(v);
    }
    if (value.is_number_integer()) {
        const int64_t v = value.get_ref<const nlohmann::json::number_integer_t&>();
        if constexpr (std::is_unsigned_v<T>) {
            if (v < 0 || uint64_t(v) < uint64_t(lo) || uint64_t(v) > uint64_t(hi)) return fail();
        } else {
            if (v < int64_t(lo) || v > int64_t(hi)) return fail();
        }
        return T(v);
    }
    return fail();
}

// obj[key], required: Error "missing '<name>'" when absent (obj must be an object).
template <class T>
T jsonInt(const nlohmann::json& obj, const char* key, T lo, T hi, const std::string& name) {
    if (!obj.is_object()) throw Error("'" + name + "': expected an object around it");
    auto it = obj.find(key);
    if (it == obj.end()) throw Error("missing '" + name + "'");
    return jsonInt<T>(*it, lo, hi, name);
}

// obj[key], or `fallback` when absent (or obj is not an object).
template <class T>
T jsonIntOr(const nlohmann::json& obj, const char* key, T fallback, T lo, T hi, const std::string& name) {
    if (!obj.is_object()) return fallback;
    auto it = obj.find(key);
    if (it == obj.end()) return fallback;
    return jsonInt<T>(*it, lo, hi, name);
}

// A floating-point field: any JSON number whose value is finite and fits T (a double such as 1e300
// does not fit a float, and converting it would be undefined); Error otherwise.
template <class T> T jsonNumber(const nlohmann::json& value, const std::string& name) {
    static_assert(std::is_floating_point_v<T>);
    if (value.is_number()) {
        const double d = value.get<double>();
        if (std::isfinite(d) && std::fabs(d) <= double(std::numeric_limits<T>::max())) return T(d);
    }
    std::string text = value.dump();
    if (text.size() > 40) text = text.substr(0, 37) + "...";
    throw Error("'" + name + "' must be a finite number, got " + text);
}

template <class T>
T jsonNumberOr(const nlohmann::json& obj, const char* key, T fallback, const std::string& name) {
    if (!obj.is_object()) return fallback;
    auto it = obj.find(key);
    if (it == obj.end()) return fallback;
    return jsonNumber<T>(*it, name);
}

} // namespace eigenpack
