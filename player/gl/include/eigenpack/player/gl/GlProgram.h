// Compiling the embedded shader source (player/shaders/reconstruct.glsl) into GL programs: the
// version line and stage defines are prepended here, the only thing that differs by platform.
#pragma once

#include "eigenpack/player/gl/GlApi.h"

#include <string>
#include <string_view>

namespace eigenpack::gl {

// Which GLSL the context takes: desktop core (3.3, compute 4.3) or ES (3.00, compute 3.10).
enum class GlslDialect : unsigned char { DesktopCore = 0, Es = 1 };

// The source as given to glShaderSource for one stage: version line, EP_<stage> define,
// EP_PER_CHANNEL and EP_NIBBLE (a Nibble4 basis) when asked, then the embedded file. stage:
// "RECONSTRUCT_VS", "QUAD_FS", ...
std::string shaderSource(GlslDialect dialect, std::string_view stage, bool perChannel, bool nibble = false);

// A linked program; owns the GL name.
class GlProgram {
  public:
    GlProgram() = default;
    // Compiles and links vertex + fragment stages. Throws Error with the driver's log on failure.
    GlProgram(GlslDialect dialect, std::string_view vertexStage, std::string_view fragmentStage,
              bool perChannel, bool nibble = false);
    // A compute program (GL 4.3 / ES 3.1). Throws Error on failure.
    static GlProgram compute(GlslDialect dialect, std::string_view stage, bool perChannel,
                             bool nibble = false);
    GlProgram(GlProgram&& other) noexcept;
    GlProgram& operator=(GlProgram&& other) noexcept;
    GlProgram(const GlProgram&) = delete;
    GlProgram& operator=(const GlProgram&) = delete;
    ~GlProgram();

    GLuint id() const { return mId; }
    GLint uniform(const char* name) const { return glGetUniformLocation(mId, name); }

  private:
    GLuint mId = 0;
};

} // namespace eigenpack::gl
