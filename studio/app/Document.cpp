#include "Document.h"

#include "Autosave.h"

namespace eigenpack::studio {

Document newDocument() {
    Project p;
    p.name = "untitled";
    p.volume.phantomSize = 96;
    p.transferFunction = TransferFunction::preset(TfPreset::CtSkin);
    p.imageWidth = 128;
    p.imageHeight = 128;
    return documentFromProject(std::move(p));
}

Document documentFromProject(Project project) {
    Document doc;
    doc.volume = std::make_shared<const Volume>(loadProjectVolume(project));
    doc.project = std::move(project);
    return doc;
}

Document openDocument(const std::filesystem::path& projectFile) {
    return documentFromProject(loadProject(projectFile));
}

void saveDocument(Document& doc, const std::filesystem::path& file) {
    const std::filesystem::path old = doc.project.file;
    saveProject(file, doc.project);
    doc.project.file = file;
    doc.dirty = false;
    removeAutosave(file);
    if (!old.empty() && old != file) removeAutosave(old);
}

void setVolumeSource(Document& doc, const VolumeSource& source) {
    Project p = doc.project;
    p.volume = source;
    doc.volume = std::make_shared<const Volume>(loadProjectVolume(p));
    doc.project.volume = source;
    doc.imageFolder.reset();
    doc.imageFolderPath.clear();
    doc.markDirty();
}

} // namespace eigenpack::studio
