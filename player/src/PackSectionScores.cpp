// SCOR (float32, view-major) or QSCR (quantised, rANS-coded: decoded view by view).
#include "PackSections.h"
#include "eigenpack/player/Half.h"
#include "eigenpack/player/ScoreDecoding.h"
#include "eigenpack/player/StringCat.h"

namespace eigenpack::pack_sections {

void decodeScoreSection(std::span<const std::byte> bytes, const PackLayout& layout,
                        const PackEncoding& encoding, const PackSections& sections, PackModel& model,
                        const std::string& sourceName) {
    const PackHeader& h = layout.header;
    const bool quantized = encoding.quantized;
    const PackSectionEntry& score = *sections.score;
    const uint64_t scoreCount = sections.scoreCount;
    if (quantized) {
        // parseCodedScores bounds the decoded count by kScoreMaxScoresPerByte x the section size.
        const CodedScores coded = parseCodedScores(bytes.subspan(size_t(score.offset), size_t(score.size)),
                                                   h.viewCount, h.scoresPerView, sourceName);
        if (coded.contextCount > 1 && h.version < 3)
            fail(sourceName, cat("section QSCR: score contexts are not supported in version ", h.version,
                                 " (from version 3)"));
        const ScoreDecoder decoder(coded, sourceName);
        model.scores.resize(size_t(scoreCount));
        model.scoreStep = coded.step;
        for (uint32_t v = 0; v < h.viewCount; ++v)
            decoder.decodeView(
                v, std::span<float>(model.scores.data() + size_t(v) * h.scoresPerView, h.scoresPerView));
        requireFinite<float>(model.scores, "section QSCR (level x step): ", sourceName);
    } else {
        model.scores.resize(size_t(scoreCount));
        const std::byte* scoreBytes = bytes.data() + score.offset;
        for (size_t i = 0; i < model.scores.size(); ++i)
            model.scores[i] = loadLeF32(scoreBytes + 4 * i);
        requireFinite<float>(model.scores, "section SCOR: ", sourceName);
    }
}

} // namespace eigenpack::pack_sections
