// Video codecs as baselines for `eigenpack report --compare` (docs/compression-video.md): AV1
// (SVT-AV1, or libaom), HEVC (x265) and VP9 (libvpx) through the `ffmpeg` command line, which
// must be on PATH (Debian's ffmpeg package). Library eigenpack_core_io.
//
// Input: exactly what the other codecs get (CodecBaselines.h): each view's premultiplied RGB as
// 8-bit round(255 v / peak), piped to ffmpeg as raw rgb24 frames; ffmpeg converts to the coded
// pix_fmt (yuv444p where the encoder has it, SVT-AV1: yuv420p only), and the bitstream is decoded
// back by ffmpeg to rgb24 and measured as the other baselines are (Metrics.h). Nothing is written
// to disk: frames and bitstreams go through pipes.
//
// Sequences: each elevation ring of an azimuth x elevation grid is one sequence, its views in
// azimuth order (the set's index order); an octahedral set codes each row of its N x N grid; a
// list of views is one sequence in index order. A sequence is coded with a key frame every `gop`
// views (gop 1: all-intra) and no frame referring to a later one (IPPP: no B-frames, no hidden
// alt-ref frames; SVT-AV1 keeps its hierarchical mini-GOP inside each closed GOP), so showing one
// view costs decoding at most `gop` frames: its GOP from the key frame up to it.
//
// Bytes: the elementary bitstreams summed over all sequences, no container: AV1 as low-overhead
// OBUs (temporal delimiters and the sequence header included), HEVC as Annex B (start codes and
// VPS / SPS / PPS included), VP9 as the frames of the IVF file (its 32-byte header and 12-byte
// frame headers subtracted).
#pragma once

#include "eigenpack/core/ImageSet.h"
#include "eigenpack/io/CodecBaselines.h"

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace eigenpack {

enum class VideoCodec {
    Av1,    // libsvtav1, yuv420p (SVT-AV1 codes 4:2:0 only), preset `svtPreset`
    Av1Aom, // libaom-av1, yuv444p, good quality, cpu-used `aomCpuUsed`
    Hevc,   // libx265, yuv444p, preset `x265Preset`, tune psnr
    Vp9,    // libvpx-vp9, yuv444p (profile 1), deadline good, cpu-used `vp9CpuUsed`
};

// "av1", "av1-aom", "hevc", "vp9" (the names of the CLI and of compare.csv's methods).
const char* videoCodecName(VideoCodec codec);
// The ffmpeg encoder it needs ("libsvtav1", ...) and the pix_fmt it codes.
const char* videoEncoderName(VideoCodec codec);
const char* videoPixelFormat(VideoCodec codec);
// Parses a name of videoCodecName; throws Error listing the names otherwise.
VideoCodec videoCodecFromName(const std::string& name);

struct VideoBaselineSettings {
    std::vector<VideoCodec> codecs{VideoCodec::Av1, VideoCodec::Hevc, VideoCodec::Vp9};
    std::vector<int> gops{1, 10}; // 1: all-intra; g > 1: a key frame every g views of a sequence
    // Constant-quality points (ffmpeg -crf; lower = better) per codec; empty: the defaults below.
    std::vector<int> av1Crf, av1AomCrf, hevcCrf, vp9Crf;
    int svtPreset = 8;                 // 0 (slowest) ... 13
    int aomCpuUsed = 6;                // 0 ... 8
    std::string x265Preset = "medium"; // ultrafast ... placebo
    int vp9CpuUsed = 4;                // 0 ... 8 (deadline good)
    int threads = 0;                   // sequences coded at once (parallelFor): 0 = hardware concurrency
    std::string ffmpeg = "ffmpeg";     // the executable (looked up on PATH)
};

// The default quality points of a codec (each spans roughly WebP q50 ... q97's bytes on the
// shared volumes).
std::vector<int> defaultVideoCrf(VideoCodec codec);

// What the ffmpeg on PATH can do: `missing` has one line per configured codec that cannot run
// ("ffmpeg not found on PATH: video baselines skipped", "ffmpeg has no libx265 encoder: hevc
// skipped"); `usable` the codecs that can.
struct VideoProbe {
    std::vector<VideoCodec> usable;
    std::vector<std::string> missing;
};
VideoProbe probeVideoCodecs(const VideoBaselineSettings& settings);

// The sequences a set is coded as (view indices, in coding order; see the header comment).
std::vector<std::vector<int>> videoSequences(const ImageSet& set);

// Frames decoded to show one view with key frames every `gop` views of sequences of these
// lengths: the worst case and the mean over all views (IPPP: a view at position i of its GOP
// needs i + 1 frames).
struct RandomAccess {
    int worst = 1;
    double mean = 1;
};
RandomAccess videoRandomAccess(const std::vector<std::vector<int>>& sequences, int gop);

// One point per usable codec x gop x quality, in that order: method "<codec>-intra" (gop 1) or
// "<codec>-gop<g>", params "crf Q <encoder> <preset> <pix_fmt>"; accessFrames = the worst
// random-access cost; playerBytes = one decoded RGBA8 texture (W x H x 4) + the bitstream bytes
// (kept in CPU memory). Codecs probeVideoCodecs finds unusable are skipped (their lines go to
// progress). progress(label) is called before each point. Throws Error naming the codec and the sequence
// (ring) when ffmpeg fails or decodes another number of frames than it was given. One sequence through ffmpeg
// and back: `rgb24` holds `frames` frames of width x height x 3 bytes; `decoded` the frames ffmpeg decoded
// (its size / (w h 3) of them), `bytes` the bitstream's (see above). Throws Error naming the codec and `what`
// (e.g. "ring 3") when ffmpeg fails.
struct VideoSequence {
    uint64_t bytes = 0;
    std::vector<uint8_t> decoded;
    int decodedFrames = 0;
};
VideoSequence codeVideoSequence(std::span<const uint8_t> rgb24, int width, int height, int frames,
                                VideoCodec codec, int crf, int gop, const VideoBaselineSettings& settings,
                                const std::string& what);

std::vector<ComparePoint> videoBaselines(const ImageSet& set, const VideoBaselineSettings& settings,
                                         const std::function<void(const std::string&)>& progress = {});

} // namespace eigenpack
