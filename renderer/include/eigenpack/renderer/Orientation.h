// Which volume axis points up in the views. Views orbit world +Y; CT stacks usually have the
// patient's long axis along the slice axis z, so a head lies on its side unless z is made "up".
#pragma once

#include "eigenpack/renderer/Volume.h"

#include <optional>
#include <string_view>

namespace eigenpack {

enum class UpAxis { PlusY, MinusY, PlusZ, MinusZ, PlusX, MinusX };

std::optional<UpAxis> upAxisFromName(std::string_view name); // "+y", "-y", "+z", "-z", "+x", "-x"
const char* toString(UpAxis a);

// A copy of the volume with its axes permuted (and flipped where needed to stay right-handed)
// so that the chosen axis becomes +y. Dims, spacing and the histogram follow; values do not change.
Volume reorientUp(const Volume& volume, UpAxis up);

} // namespace eigenpack
