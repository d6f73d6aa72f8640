// Video baselines (VideoBaselines.h): the ffmpeg command line through pipes (Subprocess.h).
#include "eigenpack/io/VideoBaselines.h"

#include "Subprocess.h"
#include "eigenpack/core/Metrics.h"
#include "eigenpack/core/ParallelFor.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/StringCat.h"

#include <algorithm>
#include <cstring>
#include <mutex>

namespace eigenpack {

namespace {

struct CodecInfo {
    VideoCodec codec;
    const char* name;
    const char* encoder;
    const char* pixFmt;
    const char* muxer; // ffmpeg -f of the elementary stream
    std::vector<int> crf;
};

const std::vector<CodecInfo>& codecTable() {
    // Quality points: each codec's CRF scale differs; these span roughly the bytes of WebP q50 ...
    // q97 on the shared volumes' rings (docs/compression-video.md).
    static const std::vector<CodecInfo> table{
        {VideoCodec::Av1, "av1", "libsvtav1", "yuv420p", "obu", {20, 30, 40, 50}},
        {VideoCodec::Av1Aom, "av1-aom", "libaom-av1", "yuv444p", "obu", {20, 30, 40, 50}},
        {VideoCodec::Hevc, "hevc", "libx265", "yuv444p", "hevc", {12, 20, 28, 36}},
        {VideoCodec::Vp9, "vp9", "libvpx-vp9", "yuv444p", "ivf", {20, 32, 44, 56}},
    };
    return table;
}

const CodecInfo& info(VideoCodec codec) {
    for (const CodecInfo& c : codecTable())
        if (c.codec == codec) return c;
    throw Error("video: unknown codec");
}

const std::vector<int>& crfsOf(const VideoBaselineSettings& s, VideoCodec codec) {
    const std::vector<int>* chosen = nullptr;
    switch (codec) {
    case VideoCodec::Av1:
        chosen = &s.av1Crf;
        break;
    case VideoCodec::Av1Aom:
        chosen = &s.av1AomCrf;
        break;
    case VideoCodec::Hevc:
        chosen = &s.hevcCrf;
        break;
    case VideoCodec::Vp9:
        chosen = &s.vp9Crf;
        break;
    }
    return chosen && !chosen->empty() ? *chosen : info(codec).crf;
}

std::string presetOf(const VideoBaselineSettings& s, VideoCodec codec) {
    switch (codec) {
    case VideoCodec::Av1:
        return cat("preset ", s.svtPreset);
    case VideoCodec::Av1Aom:
        return cat("cpu-used ", s.aomCpuUsed);
    case VideoCodec::Hevc:
        return cat("preset ", s.x265Preset);
    case VideoCodec::Vp9:
        return cat("cpu-used ", s.vp9CpuUsed);
    }
    return {};
}

// The encoder's options for constant quality `crf` with a key frame every `gop` frames and no
// frame referring to a later GOP; one thread each (the sequences run in parallel instead, and
// one-thread encoders give the same bits on any machine).
std::vector<std::string> encoderArgs(const VideoBaselineSettings& s, VideoCodec codec, int crf, int gop) {
    const std::string g = std::to_string(gop), q = std::to_string(crf);
    switch (codec) {
    case VideoCodec::Av1:
        // Closed GOPs of key frames; SVT-AV1's hierarchical mini-GOP stays inside each.
        return {"-c:v", "libsvtav1",      "-preset", std::to_string(s.svtPreset), "-crf", q, "-g",
                g,      "-svtav1-params", "lp=1"};
    case VideoCodec::Av1Aom:
        return {"-c:v",
                "libaom-av1",
                "-cpu-used",
                std::to_string(s.aomCpuUsed),
                "-crf",
                q,
                "-b:v",
                "0",
                "-g",
                g,
                "-keyint_min",
                g,
                "-lag-in-frames",
                "0",
                "-auto-alt-ref",
                "0",
                "-row-mt",
                "0",
                "-tiles",
                "1x1"};
    case VideoCodec::Hevc:
        return {"-c:v",
                "libx265",
                "-preset",
                s.x265Preset,
                "-tune",
                "psnr",
                "-crf",
                q,
                "-x265-params",
                "keyint=" + g + ":min-keyint=" + g +
                    ":bframes=0:scenecut=0:open-gop=0:log-level=error:pools=1:frame-threads=1"};
    case VideoCodec::Vp9:
        return {"-c:v",
                "libvpx-vp9",
                "-deadline",
                "good",
                "-cpu-used",
                std::to_string(s.vp9CpuUsed),
                "-crf",
                q,
                "-b:v",
                "0",
                "-g",
                g,
                "-keyint_min",
                g,
                "-auto-alt-ref",
                "0",
                "-lag-in-frames",
                "0",
                "-row-mt",
                "0"};
    }
    return {};
}

// The frames of an IVF file, their 12-byte headers and the 32-byte file header taken off.
uint64_t ivfPayload(const std::vector<uint8_t>& ivf, const std::string& what) {
    if (ivf.size() < 32 || std::memcmp(ivf.data(), "DKIF", 4) != 0)
        throw Error(cat(what, ": ffmpeg wrote no IVF stream"));
    const size_t header = size_t(ivf[6]) | size_t(ivf[7]) << 8;
    uint64_t payload = 0;
    for (size_t at = header; at < ivf.size();) {
        if (at + 12 > ivf.size()) throw Error(cat(what, ": truncated IVF frame header"));
        const uint64_t size = uint64_t(ivf[at]) | uint64_t(ivf[at + 1]) << 8 | uint64_t(ivf[at + 2]) << 16 |
                              uint64_t(ivf[at + 3]) << 24;
        at += 12;
        if (size > ivf.size() - at) throw Error(cat(what, ": truncated IVF frame"));
        payload += size;
        at += size_t(size);
    }
    return payload;
}

const std::vector<std::string> kQuiet{"-hide_banner", "-nostdin", "-loglevel", "error"};

} // namespace

const char* videoCodecName(VideoCodec codec) {
    return info(codec).name;
}
const char* videoEncoderName(VideoCodec codec) {
    return info(codec).encoder;
}
const char* videoPixelFormat(VideoCodec codec) {
    return info(codec).pixFmt;
}

VideoCodec videoCodecFromName(const std::string& name) {
    std::string names;
    for (const CodecInfo& c : codecTable()) {
        if (name == c.name) return c.codec;
        names += std::string(names.empty() ? "" : ", ") + c.name;
    }
    throw Error(cat("unknown video codec '", name, "' (known: ", names, ")"));
}

std::vector<int> defaultVideoCrf(VideoCodec codec) {
    return info(codec).crf;
}

VideoProbe probeVideoCodecs(const VideoBaselineSettings& s) {
    VideoProbe probe;
    if (s.codecs.empty()) return probe;
    std::vector<std::string> argv{s.ffmpeg};
    argv.insert(argv.end(), kQuiet.begin(), kQuiet.end());
    argv.push_back("-encoders");
    const detail::ProcessResult encoders = detail::runPiped(argv, {});
    argv.back() = "-decoders";
    const detail::ProcessResult decoders = detail::runPiped(argv, {});
    if (!encoders.started || encoders.exitCode != 0 || decoders.exitCode != 0) {
        probe.missing.push_back(
            cat(s.ffmpeg, " not found on PATH (Debian package ffmpeg): video baselines skipped"));
        return probe;
    }
    const std::string enc(encoders.out.begin(), encoders.out.end());
    const std::string dec(decoders.out.begin(), decoders.out.end());
    auto lists = [](const std::string& table, const std::string& what) {
        return table.find(" " + what + " ") != std::string::npos;
    };
    for (VideoCodec c : s.codecs) {
        const CodecInfo& i = info(c);
        const char* decoder = c == VideoCodec::Vp9 ? "vp9" : c == VideoCodec::Hevc ? "hevc" : nullptr;
        const bool canDecode =
            decoder ? lists(dec, decoder) : lists(dec, "libdav1d") || lists(dec, "libaom-av1");
        if (!lists(enc, i.encoder))
            probe.missing.push_back(cat("ffmpeg has no ", i.encoder, " encoder: ", i.name, " skipped"));
        else if (!canDecode)
            probe.missing.push_back(cat("ffmpeg has no decoder for ", i.name, ": ", i.name, " skipped"));
        else
            probe.usable.push_back(c);
    }
    return probe;
}

std::vector<std::vector<int>> videoSequences(const ImageSet& set) {
    std::vector<std::vector<int>> out;
    const int n = set.size();
    int rowLength = n;
    if (set.viewSet.size() == n && set.viewSet.fromSettings()) {
        const ViewSetSettings& vs = set.viewSet.settings();
        if (vs.layout == ViewLayout::AzimuthElevation)
            rowLength = vs.azimuthCount;
        else
            rowLength = vs.octahedralSize;
    }
    rowLength = std::clamp(rowLength, 1, std::max(1, n));
    for (int start = 0; start < n; start += rowLength) {
        std::vector<int> seq;
        for (int v = start; v < std::min(n, start + rowLength); ++v)
            seq.push_back(v);
        out.push_back(std::move(seq));
    }
    return out;
}

RandomAccess videoRandomAccess(const std::vector<std::vector<int>>& sequences, int gop) {
    RandomAccess r;
    const int g = std::max(1, gop);
    uint64_t frames = 0, decoded = 0;
    r.worst = 1;
    for (const auto& seq : sequences) {
        const int n = int(seq.size());
        for (int i = 0; i < n; ++i) {
            const int cost = i % g + 1;
            r.worst = std::max(r.worst, cost);
            decoded += uint64_t(cost);
        }
        frames += uint64_t(n);
    }
    r.mean = frames ? double(decoded) / double(frames) : 1.0;
    return r;
}

VideoSequence codeVideoSequence(std::span<const uint8_t> rgb24, int width, int height, int frames,
                                VideoCodec codec, int crf, int gop, const VideoBaselineSettings& s,
                                const std::string& what) {
    const CodecInfo& ci = info(codec);
    const std::string where = cat(ci.name, " crf ", crf, " gop ", gop, ", ", what);
    const size_t frameBytes = size_t(width) * size_t(height) * 3;
    if (frames <= 0 || rgb24.size() != frameBytes * size_t(frames))
        throw Error(cat(where, ": expected ", frames, " frames of ", width, "x", height));
    // SVT-AV1 logs its configuration to stderr by itself; errors only.
    const std::vector<std::string> env{"SVT_LOG=1"};

    std::vector<std::string> enc{s.ffmpeg};
    enc.insert(enc.end(), kQuiet.begin(), kQuiet.end());
    for (const char* a : {"-f", "rawvideo", "-pix_fmt", "rgb24", "-s"})
        enc.emplace_back(a);
    enc.push_back(cat(width, "x", height));
    for (const char* a : {"-r", "25", "-i", "pipe:0", "-threads", "1"})
        enc.emplace_back(a);
    // SVT-AV1 codes frames of at least 64 x 64 with even sides (4:2:0): smaller or odd views are
    // padded with black at the right and bottom (those bytes count) and cropped after decoding.
    const int codedW = codec == VideoCodec::Av1 ? std::max(64, (width + 1) / 2 * 2) : width;
    const int codedH = codec == VideoCodec::Av1 ? std::max(64, (height + 1) / 2 * 2) : height;
    const bool padded = codedW != width || codedH != height;
    if (padded) {
        enc.emplace_back("-vf");
        enc.push_back(cat("pad=", codedW, ":", codedH, ":0:0:black"));
    }
    enc.emplace_back("-pix_fmt");
    enc.emplace_back(ci.pixFmt);
    for (const std::string& a : encoderArgs(s, codec, crf, gop))
        enc.push_back(a);
    for (const char* a : {"-f", ci.muxer, "pipe:1"})
        enc.emplace_back(a);
    const detail::ProcessResult coded = detail::runPiped(enc, rgb24, env);
    if (!coded.started) throw Error(cat(where, ": cannot run ", s.ffmpeg));
    if (coded.exitCode != 0 || coded.out.empty())
        throw Error(cat(where, ": ffmpeg encode failed: ", detail::reasonLine(coded.err)));

    std::vector<std::string> dec{s.ffmpeg};
    dec.insert(dec.end(), kQuiet.begin(), kQuiet.end());
    for (const char* a : {"-threads", "1", "-f", ci.muxer, "-i", "pipe:0", "-fps_mode", "passthrough"})
        dec.emplace_back(a);
    if (padded) {
        dec.emplace_back("-vf");
        dec.push_back(cat("crop=", width, ":", height, ":0:0"));
    }
    for (const char* a : {"-f", "rawvideo", "-pix_fmt", "rgb24", "pipe:1"})
        dec.emplace_back(a);
    detail::ProcessResult back = detail::runPiped(dec, coded.out, env);
    if (back.exitCode != 0) throw Error(cat(where, ": ffmpeg decode failed: ", detail::reasonLine(back.err)));
    VideoSequence r;
    r.bytes = codec == VideoCodec::Vp9 ? ivfPayload(coded.out, where) : uint64_t(coded.out.size());
    if (back.out.size() % frameBytes != 0)
        throw Error(cat(where, ": decoded ", back.out.size(), " bytes, not whole ", width, "x", height,
                        " rgb24 frames"));
    r.decodedFrames = int(back.out.size() / frameBytes);
    r.decoded = std::move(back.out);
    return r;
}

std::vector<ComparePoint> videoBaselines(const ImageSet& set, const VideoBaselineSettings& s,
                                         const std::function<void(const std::string&)>& progress) {
    if (set.size() == 0) throw Error("video baselines: empty image set");
    auto say = [&](const std::string& label) {
        if (progress) progress(label);
    };
    const VideoProbe probe = probeVideoCodecs(s);
    for (const std::string& line : probe.missing)
        say(line);
    const int w = set.width(), h = set.height();
    const float peak = codecPeak(set);
    const std::vector<std::vector<int>> sequences = videoSequences(set);
    const size_t frameBytes = size_t(w) * size_t(h) * 3;
    // The 8-bit frames of every sequence, once (the codec input of CodecBaselines.h as rgb24).
    std::vector<std::vector<uint8_t>> input(sequences.size());
    for (size_t q = 0; q < sequences.size(); ++q) {
        input[q].resize(frameBytes * sequences[q].size());
        for (size_t f = 0; f < sequences[q].size(); ++f) {
            const ImageRGBA& img = set.images[size_t(sequences[q][f])];
            uint8_t* dst = input[q].data() + f * frameBytes;
            for (size_t i = 0; i < img.pixelCount(); ++i)
                for (size_t c = 0; c < 3; ++c)
                    dst[3 * i + c] = codecByte(img.rgba[4 * i + c], peak);
        }
    }
    const char* sequenceName = set.viewSet.isGrid() ? "ring " : "sequence ";
    std::vector<ComparePoint> out;
    for (VideoCodec codec : probe.usable) {
        const CodecInfo& ci = info(codec);
        for (int gop : s.gops) {
            const int g = std::max(1, gop);
            const std::string mode = g == 1 ? "intra" : cat("gop", g);
            for (int crf : crfsOf(s, codec)) {
                say(cat(ci.name, " ", mode, " crf ", crf));
                std::vector<double> mse(size_t(set.size())), ssimOf(size_t(set.size()));
                std::vector<uint64_t> bytes(sequences.size());
                parallelFor(
                    sequences.size(),
                    [&](size_t q, int) {
                        const int frames = int(sequences[q].size());
                        const VideoSequence seq =
                            codeVideoSequence(input[q], w, h, frames, codec, crf, g, s,
                                              cat(sequenceName, q, " (views ", sequences[q].front(), "-",
                                                  sequences[q].back(), ")"));
                        if (seq.decodedFrames != frames)
                            throw Error(cat(ci.name, " crf ", crf, " gop ", g, ", ", sequenceName, q,
                                            ": ffmpeg decoded ", seq.decodedFrames, " frames of ", frames));
                        bytes[q] = seq.bytes;
                        ImageRGBA test(w, h);
                        for (int f = 0; f < frames; ++f) {
                            const uint8_t* src = seq.decoded.data() + size_t(f) * frameBytes;
                            for (size_t i = 0; i < test.pixelCount(); ++i) {
                                for (size_t c = 0; c < 3; ++c)
                                    test.rgba[4 * i + c] = codecValue(src[3 * i + c], peak);
                                test.rgba[4 * i + 3] = 1.0f;
                            }
                            const int v = sequences[q][size_t(f)];
                            const ViewMetrics m =
                                measureView(set.images[size_t(v)], test, SsimSet::Gaussian11);
                            mse[size_t(v)] = m.mse;
                            ssimOf[size_t(v)] = m.ssim;
                        }
                    },
                    s.threads);
                ComparePoint p;
                p.method = cat(ci.name, "-", mode);
                p.params = cat("crf ", crf, " ", ci.encoder, " ", presetOf(s, codec), " ",
                               ci.pixFmt); // no commas: a CSV field
                for (uint64_t b : bytes)
                    p.bytes += b;
                p.psnrDb = setPsnr(mse);
                double sum = 0;
                for (double q : ssimOf)
                    sum += q;
                p.ssim = sum / double(ssimOf.size());
                p.peak = peak;
                p.playerBytes = p.bytes + uint64_t(w) * uint64_t(h) * 4;
                p.accessFrames = videoRandomAccess(sequences, g).worst;
                out.push_back(std::move(p));
            }
        }
    }
    return out;
}

} // namespace eigenpack
