// cat("a", 1, "b"): a string built by appending its parts (numbers through std::to_string).
// Error messages use it because GCC 12 at -O3 warns falsely (-Wrestrict) on chains of
// std::string operator+. Standard library only, so the vendorable pack reader can use it.
#pragma once

#include <string>
#include <type_traits>

namespace eigenpack {

namespace detail {
template <class T> void appendPart(std::string& s, const T& v) {
    if constexpr (std::is_arithmetic_v<T>) {
        s.append(std::to_string(v));
    } else {
        s.append(v);
    }
}
} // namespace detail

template <class... T> std::string cat(const T&... parts) {
    std::string s;
    (detail::appendPart(s, parts), ...);
    return s;
}

} // namespace eigenpack
