// The open document: a project, its loaded volume (or an image folder used instead of a volume),
// and whether it has unsaved changes. Owned by App; panels edit `project` and call markDirty().
#pragma once

#include "eigenpack/core/ImageSet.h"
#include "eigenpack/pipeline/Project.h"
#include "eigenpack/renderer/Volume.h"

#include <filesystem>
#include <memory>

namespace eigenpack::studio {

struct Document {
    Project project;
    std::shared_ptr<const Volume> volume;        // never null after newDocument / openDocument
    std::shared_ptr<const ImageSet> imageFolder; // set: analysis and bake use these images
    std::filesystem::path imageFolderPath;
    bool dirty = false;
    uint64_t revision = 0; // bumped by every edit (autosave compares it)

    void markDirty() {
        dirty = true;
        ++revision;
    }
};

// The built-in default: the 96^3 Shepp-Logan phantom with the project defaults.
Document newDocument();
// Loads the project and its volume. Throws Error naming the file.
Document openDocument(const std::filesystem::path& projectFile);
// Builds a document around an already parsed project (autosave recovery). Throws Error.
Document documentFromProject(Project project);
// Saves to `file` (atomic), makes it the document's file, clears dirty, removes the autosave.
void saveDocument(Document& doc, const std::filesystem::path& file);
// Replaces the volume source and reloads it. Throws Error naming the file; doc is unchanged then.
void setVolumeSource(Document& doc, const VolumeSource& source);

} // namespace eigenpack::studio
