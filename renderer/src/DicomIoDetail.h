// Test hooks of the DICOM reader's child process (DicomIo.cpp). Private to eigenpack_renderer; only
// tests call these. Production code picks the path from the environment alone:
// EIGENPACK_DICOM_IN_PROCESS=1 (read once) runs GDCM in the calling process, as the fuzz campaign
// does to find GDCM's bugs; anything else runs it in a child.
#pragma once

#include <cstddef>

namespace eigenpack::dicomio::testing {

enum class Decode { FromEnvironment, Child, InProcess };
// Which path the next loads take (FromEnvironment: the default).
void setDecode(Decode decode);

// A fault the child raises right before GDCM reads item `index`: a file of the header scan
// (inScan; index = the number of files: after the scan, before the parent's request for the
// slices) or a slice of the decode, in position order. CutShort: half a record, then exit 0;
// Oversized: a record claiming a 4 GiB value or message; Hang: waits for ever.
enum class ChildFault { None, Abort, Segfault, ExitNonZero, CutShort, Oversized, Hang };
void setChildFault(ChildFault fault, bool inScan = false, size_t index = 0);

// How long the parent waits for a byte from the child (0: the default, 60 s).
void setChildTimeoutMs(int ms);

// Hands every file to GDCM without the structural check (plausibleDicomFile): the inputs that
// crash GDCM itself then reach it, to show the child contains them. Never safe in-process.
void setSkipStructureCheck(bool skip);

} // namespace eigenpack::dicomio::testing
