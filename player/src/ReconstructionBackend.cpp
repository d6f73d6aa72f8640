#include "eigenpack/player/ReconstructionBackend.h"

#include "eigenpack/player/Error.h"

#include <string>

namespace eigenpack {

void checkView(const RuntimePack& pack, int view) {
    if (view < 0 || view >= pack.viewCount)
        throw Error(std::string("reconstruct: view ")
                        .append(std::to_string(view))
                        .append(" outside [0, ")
                        .append(std::to_string(pack.viewCount))
                        .append(")"));
}

void ReconstructionBackend::reconstruct(int view, ImageRGBA& out) {
    if (out.width != mWidth || out.height != mHeight || out.rgba.size() != out.pixelCount() * 4)
        out = ImageRGBA(mWidth, mHeight);
    reconstruct(view, out.rgba.data());
}

} // namespace eigenpack
