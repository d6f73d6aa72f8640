// The DICOM series reader: input = one slice, read as series/a.dcm (the reader then reads its
// series from the folder); an optional "\n--SLICE--\n" splits off a second slice, series/b.dcm,
// and the folder is read instead. Built only with GDCM (EIGENPACK_HAVE_GDCM).
#include "FuzzSupport.h"
#include "eigenpack/renderer/VolumeIo.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace eigenpack::fuzz;
    const auto [first, second] = splitAt(data, size, "\n--SLICE--\n");
    const std::filesystem::path folder = scratchDir() / "series";
    std::filesystem::create_directories(folder);
    writeFile(folder / "a.dcm", first);
    std::error_code ec;
    if (first.size() == size) { // no separator
        std::filesystem::remove(folder / "b.dcm", ec);
        expectErrorsOnly([&] { (void)eigenpack::loadDicomSeries(folder / "a.dcm"); });
    } else {
        writeFile(folder / "b.dcm", second);
        expectErrorsOnly([&] { (void)eigenpack::loadDicomSeries(folder); });
    }
    return 0;
}
