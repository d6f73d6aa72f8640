// Force-included into the WebAssembly build only (emcc -include). Debian's emscripten 3.1.6
// ships libc++ 13, which predates std::bit_cast (libc++ 14); the player library uses it, and
// clang's __builtin_bit_cast gives the same constexpr semantics. Native builds never see this.
#pragma once

#include <bit>
#include <type_traits>

#if !defined(__cpp_lib_bit_cast) && defined(_LIBCPP_VERSION) && _LIBCPP_VERSION < 14000
namespace std {
template <class To, class From>
requires(sizeof(To) == sizeof(From) && is_trivially_copyable_v<To> &&
         is_trivially_copyable_v<From>) constexpr To bit_cast(const From& from) noexcept {
    return __builtin_bit_cast(To, from);
}
} // namespace std
#endif
