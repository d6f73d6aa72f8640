#include "ConformanceBackends.h"

#include "eigenpack/player/CpuSimdReconstructor.h"

#ifdef EIGENPACK_HAVE_OPENCL
#include "eigenpack/opencl/OpenClReconstructor.h"
#endif

namespace eigenpack::test {

namespace {

ConformanceBackend cpu(const char* name, CpuIsa isa) {
    return {name,
            [isa] {
                return cpuIsaSupported(isa) ? std::string()
                                            : std::string(cpuIsaName(isa)) + " not on this CPU";
            },
            // Two threads: the block split between threads is part of what is tested.
            [isa](const RuntimePack& pack) { return std::make_unique<CpuSimdReconstructor>(pack, 2, isa); }};
}

} // namespace

const std::vector<ConformanceBackend>& conformanceBackends() {
    static const std::vector<ConformanceBackend> backends = [] {
        std::vector<ConformanceBackend> b;
        b.push_back(cpu("cpu_scalar", CpuIsa::Scalar));
        b.push_back(cpu("cpu_avx2", CpuIsa::Avx2));
        b.push_back(cpu("cpu_avx512", CpuIsa::Avx512));
#ifdef EIGENPACK_HAVE_OPENCL
        b.push_back({"opencl",
                     [] { return openClAvailable() ? std::string() : std::string("no OpenCL device"); },
                     [](const RuntimePack& pack) { return std::make_unique<OpenClReconstructor>(pack); }});
#endif
        return b;
    }();
    return backends;
}

} // namespace eigenpack::test
