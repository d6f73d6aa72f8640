#include "eigenpack/core/AlphaSplit.h"

#include "eigenpack/core/CellPca.h"
#include "eigenpack/core/Metrics.h"
#include "eigenpack/core/ParallelFor.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/Reconstructor.h"
#include "eigenpack/player/StringCat.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <numeric>
#include <string>
#include <string_view>

namespace eigenpack {

namespace {

// One block's alpha model: its mean, the alpha row of each RGB component (regressed, or 0), and
// the PCA of what those leave: rows (pixels), eigenvalues and scores (views x rows, row-major).
struct AlphaPart {
    std::vector<float> mean;            // pixels
    std::vector<float> rgbAlphaRow;     // kRgb x pixels: alpha values of the RGB components' rows
    std::vector<double> rgbAlphaEnergy; // kRgb: alpha scatter each RGB component explains
    std::vector<float> basis;           // rows x pixels
    std::vector<double> eigenvalues;
    std::vector<float> scores; // views x rows
    double totalEnergy = 0;    // alpha scatter about the mean
    double squaredNorm = 0;    // sum of alpha^2 (the energy of an Empty block)
    int rows = 0;
};

// rgbScores(v, j) = the RGB component j's score in view v. `images` holds rows [firstRow,
// firstRow + height) of every view, the block's among them.
AlphaPart alphaPart(const ImageSet& images, int firstRow, const BlockModel& b, const float* rgbScores,
                    size_t rgbStride, bool regress, int kMax, std::vector<double>& centred,
                    std::vector<float>& buffer) {
    const int views = images.size();
    const int pixels = b.width * b.height;
    const int kRgb = b.kind == BlockKind::Pca ? b.k : 0;
    centred.assign(size_t(views) * size_t(pixels), 0.0);
    AlphaPart part;
    std::vector<double> mean(size_t(pixels), 0.0);
    for (int v = 0; v < views; ++v)
        for (int y = 0; y < b.height; ++y) {
            const float* row = images.images[size_t(v)].pixel(b.x, b.y - firstRow + y);
            for (int x = 0; x < b.width; ++x) {
                const double a = double(row[x * 4 + 3]);
                centred[size_t(v) * size_t(pixels) + size_t(y * b.width + x)] = a;
                mean[size_t(y * b.width + x)] += a;
                part.squaredNorm += a * a;
            }
        }
    if (b.kind == BlockKind::Empty) return part;
    for (double& m : mean)
        m /= double(views);
    for (int v = 0; v < views; ++v)
        for (int i = 0; i < pixels; ++i) {
            double& c = centred[size_t(v) * size_t(pixels) + size_t(i)];
            c -= mean[size_t(i)];
            part.totalEnergy += c * c;
        }
    part.mean.assign(mean.begin(), mean.end());
    part.rgbAlphaRow.assign(size_t(kRgb) * size_t(pixels), 0.0f);
    part.rgbAlphaEnergy.assign(size_t(kRgb), 0.0);
    if (regress)
        // Least squares of the centred alpha on each RGB score (the scores are orthogonal over
        // the views, so one component at a time is the joint fit), then the residual.
        for (int j = 0; j < kRgb; ++j) {
            double norm = 0;
            for (int v = 0; v < views; ++v)
                norm += double(rgbScores[size_t(v) * rgbStride + size_t(j)]) *
                        double(rgbScores[size_t(v) * rgbStride + size_t(j)]);
            if (!(norm > 0)) continue;
            std::vector<double> a(size_t(pixels), 0.0);
            for (int v = 0; v < views; ++v) {
                const double sv = double(rgbScores[size_t(v) * rgbStride + size_t(j)]);
                for (int i = 0; i < pixels; ++i)
                    a[size_t(i)] += sv * centred[size_t(v) * size_t(pixels) + size_t(i)];
            }
            double explained = 0;
            for (int i = 0; i < pixels; ++i) {
                a[size_t(i)] /= norm;
                part.rgbAlphaRow[size_t(j) * size_t(pixels) + size_t(i)] = float(a[size_t(i)]);
                explained += a[size_t(i)] * a[size_t(i)] * norm;
            }
            part.rgbAlphaEnergy[size_t(j)] = explained;
            for (int v = 0; v < views; ++v) {
                const double sv = double(rgbScores[size_t(v) * rgbStride + size_t(j)]);
                for (int i = 0; i < pixels; ++i)
                    centred[size_t(v) * size_t(pixels) + size_t(i)] -=
                        sv * double(part.rgbAlphaRow[size_t(j) * size_t(pixels) + size_t(i)]);
            }
        }
    if (kMax < 0) return part; // no alpha components: the residual is discarded
    buffer.resize(centred.size());
    for (size_t i = 0; i < centred.size(); ++i)
        buffer[i] = float(centred[i]);
    const BlockPca pca = computeBlockPca(buffer.data(), views, pixels, kMax > 0 ? kMax : pixels);
    part.rows = int(pca.basis.rows());
    part.basis.resize(size_t(part.rows) * size_t(pixels));
    part.scores.resize(size_t(views) * size_t(part.rows));
    for (int r = 0; r < part.rows; ++r) {
        part.eigenvalues.push_back(pca.eigenvalues[size_t(r)]);
        for (int i = 0; i < pixels; ++i)
            part.basis[size_t(r) * size_t(pixels) + size_t(i)] = pca.basis(r, i);
        for (int v = 0; v < views; ++v)
            part.scores[size_t(v) * size_t(part.rows) + size_t(r)] = pca.scores(v, r);
    }
    // The residual's mean is zero up to rounding (the scores are centred): fold it into the mean.
    for (int i = 0; i < pixels; ++i)
        part.mean[size_t(i)] += pca.mean(i);
    return part;
}

// The pack-level alpha functions' check: joint RGBA blocks (a per-channel pack models alpha apart).
void requireJointRgba(const PackModel& pack) {
    if (pack.channelMode != ChannelMode::JointRgba)
        throw Error("separate alpha: needs joint RGBA blocks (per-channel packs model alpha apart already)");
}

} // namespace

void fitSeparateAlpha(BlockModel& block, const ImageSet& band, int firstRow, const float* scores,
                      size_t stride) {
    if (block.channelCount != 4 || block.firstChannel != 0)
        throw Error("separate alpha: needs joint RGBA blocks (per-channel packs model alpha apart already)");
    if (block.y < firstRow || block.y + block.height > firstRow + band.height() || block.x < 0 ||
        block.x + block.width > band.width())
        throw Error("separate alpha: internal error, a block outside the band of rows given");
    std::vector<double> centred;
    std::vector<float> buffer;
    const AlphaPart a = alphaPart(band, firstRow, block, scores, stride, true, -1, centred, buffer);
    // As mergeAlphaComponents(rgb, images, 0, -1, AlphaRows::Regressed) builds the block: the same
    // values in the same order, so the two give the same bits.
    if (block.kind == BlockKind::Empty) {
        block.totalEnergy = block.discardedEnergy = block.totalEnergy + a.squaredNorm;
        return;
    }
    const int pixels = block.width * block.height;
    const int n = block.valueCount();
    const int kRgb = block.kind == BlockKind::Pca ? block.k : 0;
    for (int i = 0; i < pixels; ++i)
        block.mean[size_t(i) * 4 + 3] = a.mean[size_t(i)];
    double kept = 0, alphaTotal = 0;
    for (int j = 0; j < kRgb; ++j) {
        float* row = block.basis.data() + size_t(j) * size_t(n);
        for (int i = 0; i < pixels; ++i)
            row[i * 4 + 3] = a.rgbAlphaRow[size_t(j) * size_t(pixels) + size_t(i)];
        kept += a.rgbAlphaEnergy[size_t(j)];
        kept += block.eigenvalues[size_t(j)];
    }
    for (int j = 0; j < kRgb; ++j)
        alphaTotal += a.rgbAlphaEnergy[size_t(j)];
    if (kRgb == 0) block.kind = BlockKind::Constant;
    block.basisScale.clear();
    block.totalEnergy = block.totalEnergy + alphaTotal;
    block.discardedEnergy = std::max(0.0, block.totalEnergy - kept);
}

void fitSeparateAlpha(PackModel& pack, const ImageSet& images, int threads) {
    requireJointRgba(pack);
    if (images.size() != pack.viewCount() || images.width() != pack.imageWidth ||
        images.height() != pack.imageHeight)
        throw Error("separate alpha: the views are not the pack's (count or size)");
    parallelFor(
        pack.blocks.size(),
        [&](size_t b, int) {
            fitSeparateAlpha(pack.blocks[b], images, 0, pack.scores.data() + pack.scoreOffset[b],
                             pack.scoresPerView);
        },
        parallelThreads(threads));
    pack.basisAlphaFactor = alphaSeparateRowFactor();
}

void fitSeparateAlpha(PackModel& pack, const std::vector<int>& blocks, const RegrowRows& rows, int threads) {
    requireJointRgba(pack);
    // One band per row of cells that holds a listed block, read once.
    std::vector<int> sorted = blocks;
    for (int b : sorted)
        if (b < 0 || size_t(b) >= pack.blocks.size())
            throw Error("separate alpha: block " + std::to_string(b) + " outside the pack");
    std::sort(sorted.begin(), sorted.end(), [&](int p, int q) {
        return std::pair(pack.blocks[size_t(p)].y, p) < std::pair(pack.blocks[size_t(q)].y, q);
    });
    sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
    const int workers = parallelThreads(threads);
    ImageSet band;
    for (size_t first = 0; first < sorted.size();) {
        const BlockModel& head = pack.blocks[size_t(sorted[first])];
        size_t last = first;
        while (last < sorted.size() && pack.blocks[size_t(sorted[last])].y == head.y)
            ++last;
        int rowsNeeded = 0;
        for (size_t i = first; i < last; ++i)
            rowsNeeded = std::max(rowsNeeded, pack.blocks[size_t(sorted[i])].height);
        band.images.assign(size_t(pack.viewCount()), ImageRGBA{});
        rows(head.y, rowsNeeded, band.images);
        for (const ImageRGBA& img : band.images)
            if (img.width != pack.imageWidth || img.height != rowsNeeded ||
                img.rgba.size() != size_t(img.width) * size_t(img.height) * 4)
                throw Error("separate alpha: the rows read back are not the pack's");
        parallelFor(
            last - first,
            [&](size_t i, int) {
                const int b = sorted[first + i];
                fitSeparateAlpha(pack.blocks[size_t(b)], band, head.y,
                                 pack.scores.data() + pack.scoreOffset[size_t(b)], pack.scoresPerView);
            },
            workers);
        first = last;
    }
    pack.basisAlphaFactor = alphaSeparateRowFactor();
}

uint32_t alphaSeparateRowFactor() {
    const char* v = std::getenv("EIGENPACK_ALPHA_ROW_FACTOR");
    if (!v || !*v) return kAlphaSeparateRowFactor;
    const std::string_view s(v);
    if (s == "1" || s == "2" || s == "4" || s == "8") return uint32_t(s[0] - '0');
    throw Error(cat("EIGENPACK_ALPHA_ROW_FACTOR must be 1, 2, 4 or 8, got '", s, "'"));
}

PackModel mergeAlphaComponents(const PackModel& rgb, const ImageSet& images, double alphaWeight,
                               int alphaMaxK, AlphaRows alphaRows, int threads) {
    if (!(alphaWeight >= 0)) throw Error("separate alpha: the alpha weight must be >= 0");
    requireJointRgba(rgb);
    if (images.size() != rgb.viewCount() || images.width() != rgb.imageWidth ||
        images.height() != rgb.imageHeight)
        throw Error("separate alpha: the views (" + std::to_string(images.size()) + " of " +
                    std::to_string(images.width()) + " x " + std::to_string(images.height()) +
                    ") are not the pack's (" + std::to_string(rgb.viewCount()) + " of " +
                    std::to_string(rgb.imageWidth) + " x " + std::to_string(rgb.imageHeight) + ")");
    const int views = rgb.viewCount();
    const size_t blocks = rgb.blocks.size();
    std::vector<AlphaPart> parts(blocks);
    const int workers = parallelThreads(threads);
    std::vector<std::vector<float>> buffers(static_cast<size_t>(workers));
    std::vector<std::vector<double>> centred(static_cast<size_t>(workers));
    parallelFor(
        blocks,
        [&](size_t b, int worker) {
            const BlockModel& m = rgb.blocks[b];
            if (m.channelCount != 4 || m.firstChannel != 0)
                throw Error("separate alpha: block " + std::to_string(b) + " is not joint RGBA");
            parts[b] = alphaPart(images, 0, m, rgb.scores.data() + rgb.scoreOffset[b], rgb.scoresPerView,
                                 alphaRows == AlphaRows::Regressed, alphaMaxK, centred[size_t(worker)],
                                 buffers[size_t(worker)]);
        },
        workers);

    PackModel out = rgb;
    out.scoreStep = 0;
    out.quantizedBasis = out.transformedBasis = false;
    out.meanStep = 0;
    out.basisAlphaFactor =
        alphaWeight == 0 && alphaRows == AlphaRows::Regressed ? alphaSeparateRowFactor() : 1;
    std::vector<uint32_t> offset(blocks, 0);
    uint32_t perView = 0;
    // For each block, its components in merged order: index < k RGB, >= k alpha (index - k).
    std::vector<std::vector<int>> order(blocks);
    for (size_t b = 0; b < blocks; ++b) {
        const BlockModel& src = rgb.blocks[b];
        BlockModel& dst = out.blocks[b];
        const AlphaPart& a = parts[b];
        const int pixels = src.width * src.height;
        const int n = src.valueCount();
        if (src.kind == BlockKind::Empty) {
            dst.totalEnergy = dst.discardedEnergy = src.totalEnergy + a.squaredNorm;
            offset[b] = perView;
            continue;
        }
        const int kRgb = src.kind == BlockKind::Pca ? src.k : 0;
        std::vector<int>& ord = order[b];
        ord.resize(size_t(kRgb + a.rows));
        std::iota(ord.begin(), ord.end(), 0);
        auto weighted = [&](int c) {
            return c < kRgb ? src.eigenvalues[size_t(c)] + alphaWeight * a.rgbAlphaEnergy[size_t(c)]
                            : alphaWeight * a.eigenvalues[size_t(c - kRgb)];
        };
        std::stable_sort(ord.begin(), ord.end(), [&](int p, int q) { return weighted(p) > weighted(q); });
        dst.mean = src.mean;
        for (int i = 0; i < pixels; ++i)
            dst.mean[size_t(i) * 4 + 3] = a.mean[size_t(i)];
        dst.k = int(ord.size());
        dst.kind = dst.k > 0 ? BlockKind::Pca : BlockKind::Constant;
        dst.basis.assign(size_t(dst.k) * size_t(n), 0.0f);
        dst.eigenvalues.clear();
        dst.basisScale.clear();
        double kept = 0;
        for (int j = 0; j < dst.k; ++j) {
            const int c = ord[size_t(j)];
            float* row = dst.basis.data() + size_t(j) * size_t(n);
            if (c < kRgb) {
                const float* from = src.basis.data() + size_t(c) * size_t(n);
                for (int i = 0; i < pixels; ++i) {
                    for (int ch = 0; ch < 3; ++ch)
                        row[i * 4 + ch] = from[i * 4 + ch];
                    row[i * 4 + 3] = a.rgbAlphaRow[size_t(c) * size_t(pixels) + size_t(i)];
                }
                // The scatter of its scores; the row's norm is above 1 by its alpha values.
                dst.eigenvalues.push_back(src.eigenvalues[size_t(c)]);
                kept += a.rgbAlphaEnergy[size_t(c)];
            } else {
                const float* from = a.basis.data() + size_t(c - kRgb) * size_t(pixels);
                for (int i = 0; i < pixels; ++i)
                    row[i * 4 + 3] = from[i];
                dst.eigenvalues.push_back(a.eigenvalues[size_t(c - kRgb)]);
            }
            kept += dst.eigenvalues.back();
        }
        // Without alpha components (alphaMaxK < 0, weight 0) the alpha the regressed rows leave
        // is not modelled and weighs nothing: it is not counted as discarded energy either, which
        // the planner would take for RGB error (its prediction) and for a block still worth growing.
        double alphaTotal = a.totalEnergy;
        if (alphaMaxK < 0) {
            alphaTotal = 0;
            for (int j = 0; j < kRgb; ++j)
                alphaTotal += a.rgbAlphaEnergy[size_t(j)];
        }
        dst.totalEnergy = src.totalEnergy + alphaTotal;
        dst.discardedEnergy = std::max(0.0, dst.totalEnergy - kept);
        offset[b] = perView;
        perView += uint32_t(dst.k);
    }
    out.scoreOffset = offset;
    out.scoresPerView = perView;
    out.scores.assign(size_t(views) * size_t(perView), 0.0f);
    for (int v = 0; v < views; ++v)
        for (size_t b = 0; b < blocks; ++b) {
            const BlockModel& src = rgb.blocks[b];
            const int kRgb = src.kind == BlockKind::Pca ? src.k : 0;
            const AlphaPart& a = parts[b];
            float* to = out.scores.data() + size_t(v) * perView + offset[b];
            for (size_t j = 0; j < order[b].size(); ++j) {
                const int c = order[b][j];
                to[j] = c < kRgb ? rgb.scores[size_t(v) * rgb.scoresPerView + rgb.scoreOffset[b] + size_t(c)]
                                 : a.scores[size_t(v) * size_t(a.rows) + size_t(c - kRgb)];
            }
        }
    return out;
}

namespace {

// The RGB-only bake's settings of a separate-alpha bake (dropAlpha), after its checks.
BakeSettings separateRgbSettings(const BakeSettings& settings) {
    if (settings.dropAlpha) throw Error("separate alpha: the settings drop alpha");
    if (settings.channelMode != ChannelMode::JointRgba)
        throw Error("separate alpha: needs joint RGBA (per-channel bakes model alpha apart already)");
    BakeSettings rgbSettings = settings;
    setAlphaMode(rgbSettings, AlphaMode::Drop); // a project's separateAlpha is what is asked for here
    return rgbSettings;
}

} // namespace

PackModel bakePackAlphaSeparate(const ImageSet& images, const BakeSettings& settings, double alphaWeight,
                                AlphaRows alphaRows, const BakeProgress& progress) {
    const PackModel rgb = bakePack(images, separateRgbSettings(settings), progress);
    const int kMax =
        settings.budget.mode == BudgetMode::FixedK ? settings.budget.fixedK : settings.budget.maxK;
    if (progress.cancel && progress.cancel->load()) throw Error("bake cancelled");
    return mergeAlphaComponents(rgb, images, alphaWeight, std::max(1, kMax), alphaRows, settings.threads);
}

PackModel bakePackAlphaSeparateToGrow(const ImageSet& images, const BakeSettings& settings, PackModel& rgb,
                                      const BakeProgress& progress) {
    rgb = bakePack(images, separateRgbSettings(settings), progress);
    if (progress.cancel && progress.cancel->load()) throw Error("bake cancelled");
    return mergeAlphaComponents(rgb, images, 0.0, -1, AlphaRows::Regressed, settings.threads);
}

RdRegrow alphaSeparateRegrow(const ImageSet& images, const BakeSettings& settings, PackModel& rgb,
                             const BakeProgress& progress) {
    return [&images, &rgb, rgbSettings = separateRgbSettings(settings),
            progress](PackModel& full, const std::vector<int>& blocks, const std::vector<int>& k) {
        regrowBlocks(images, rgbSettings, rgb, blocks, k, progress);
        full = mergeAlphaComponents(rgb, images, 0.0, -1, AlphaRows::Regressed, rgbSettings.threads);
    };
}

PackModel bakePackAlphaWeighted(ImageSet& images, const BakeSettings& settings, double alphaWeight,
                                const BakeProgress& progress) {
    if (settings.dropAlpha) throw Error("weighted alpha: the settings drop alpha");
    if (settings.channelMode != ChannelMode::JointRgba)
        throw Error("weighted alpha: needs joint RGBA (per-channel bakes model alpha apart already)");
    if (!(alphaWeight > 0) || !std::isfinite(alphaWeight))
        throw Error("weighted alpha: the alpha weight must be > 0 (0 is bakePackAlphaSeparate's regression)");
    const float gamma = float(std::sqrt(alphaWeight));
    // Alpha scaled by gamma for the PCA, restored exactly afterwards from a copy.
    std::vector<float> alpha;
    alpha.reserve(size_t(images.size()) * size_t(images.width()) * size_t(images.height()));
    for (ImageRGBA& img : images.images)
        for (size_t p = 0; p < img.pixelCount(); ++p) {
            alpha.push_back(img.rgba[p * 4 + 3]);
            img.rgba[p * 4 + 3] *= gamma;
        }
    BakeSettings s = settings;
    setAlphaMode(s, AlphaMode::Keep); // the weighted joint PCA (a project's separateAlpha asks for it)
    s.budget.transparentAlpha *= gamma;
    PackModel pack;
    try {
        pack = bakePack(images, s, progress);
    } catch (...) {
        size_t at = 0;
        for (ImageRGBA& img : images.images)
            for (size_t p = 0; p < img.pixelCount(); ++p)
                img.rgba[p * 4 + 3] = alpha[at++];
        throw;
    }
    size_t at = 0;
    for (ImageRGBA& img : images.images)
        for (size_t p = 0; p < img.pixelCount(); ++p)
            img.rgba[p * 4 + 3] = alpha[at++];
    const float inv = 1.0f / gamma;
    for (BlockModel& b : pack.blocks) {
        for (size_t i = 3; i < b.mean.size(); i += 4)
            b.mean[i] *= inv;
        for (size_t i = 3; i < b.basis.size(); i += 4)
            b.basis[i] *= inv;
    }
    return pack;
}

AlphaMetrics measureAlpha(const PackModel& pack, const ImageSet& truth, int threads) {
    if (truth.size() != pack.viewCount() || truth.width() != pack.imageWidth ||
        truth.height() != pack.imageHeight)
        throw Error("alpha metrics: the views are not the pack's (count or size)");
    struct Sums {
        double sq = 0, white = 0, maxError = 0;
        uint64_t agree = 0, silhouette = 0, silhouetteAgree = 0;
    };
    const int workers = parallelThreads(threads);
    std::vector<Sums> sums(static_cast<size_t>(workers));
    std::vector<ImageRGBA> scratch(static_cast<size_t>(workers));
    parallelFor(
        size_t(truth.size()),
        [&](size_t v, int worker) {
            ImageRGBA& out = scratch[size_t(worker)];
            reconstructView(pack, int(v), out);
            const ImageRGBA& ref = truth.images[v];
            Sums& s = sums[size_t(worker)];
            for (size_t p = 0; p < ref.pixelCount(); ++p) {
                const float* t = ref.rgba.data() + p * 4;
                const float* r = out.rgba.data() + p * 4;
                const double e = double(r[3]) - double(t[3]);
                s.sq += e * e;
                s.maxError = std::max(s.maxError, std::abs(e));
                for (int c = 0; c < 3; ++c) {
                    const double w =
                        (double(r[c]) + 1.0 - double(r[3])) - (double(t[c]) + 1.0 - double(t[3]));
                    s.white += w * w;
                }
                const bool inT = t[3] >= 0.5f, inR = r[3] >= 0.5f;
                s.agree += inT == inR;
                if (t[3] > 0 || r[3] > 0) {
                    ++s.silhouette;
                    s.silhouetteAgree += inT == inR;
                }
            }
        },
        workers);
    Sums all;
    for (const Sums& s : sums) {
        all.sq += s.sq;
        all.white += s.white;
        all.maxError = std::max(all.maxError, s.maxError);
        all.agree += s.agree;
        all.silhouette += s.silhouette;
        all.silhouetteAgree += s.silhouetteAgree;
    }
    const double pixels = double(truth.size()) * double(truth.width()) * double(truth.height());
    AlphaMetrics m;
    m.psnr = all.sq > 0 ? 10.0 * std::log10(pixels / all.sq) : INFINITY;
    m.psnrOverWhite = all.white > 0 ? 10.0 * std::log10(3.0 * pixels / all.white) : INFINITY;
    m.maxError = all.maxError;
    m.coverageAgreement = double(all.agree) / pixels;
    m.silhouetteAgreement = all.silhouette ? double(all.silhouetteAgree) / double(all.silhouette) : 1.0;
    return m;
}

} // namespace eigenpack
