// The span samplers of the CPU march (RayMarchCpu.h) by name, for tests and benchmarks: each
// compares the paths a build holds on the same rays. Defined in RayCaster.cpp, which is compiled
// with -ffp-contract=off: the paths round there as the ray caster's own calls do.
#pragma once

#include "eigenpack/renderer/RayCasterShared.h"

namespace eigenpack::detail {

// Scalar always; AVX2 + FMA (8 samples a step) where the build targets both; AVX-512 (16) where it
// targets AVX-512F (-march=native on a CPU that has it; -mno-avx512f takes it out).
enum class MarchPath { Scalar, Avx2, Avx512 };

// Whether this build compiled `path` (a build runs only on CPUs with the instructions it targets).
bool marchPathCompiled(MarchPath path);

// The path the ray caster's march uses in this build: the widest one compiled.
MarchPath marchPathUsed();

// "scalar", "avx2", "avx512".
const char* marchPathName(MarchPath path);

// Samples [i0, i1) of ray s (all before the last sample, none in an empty brick) on `path`,
// composited into acc: the index of the sample that terminated the ray, or -1. Throws
// eigenpack::Error for a path this build did not compile.
int marchRunOn(MarchPath path, const VolumeView& v, const TfLut& lut, const MarchParams& mp,
               const RaySetup& s, int i0, int i1, float acc[4]);

} // namespace eigenpack::detail
