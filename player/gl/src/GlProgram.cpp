#include "eigenpack/player/gl/GlProgram.h"

#include "eigenpack/player/Error.h"
#include "eigenpack/player/StringCat.h"
#include "eigenpack/player/gl/EmbeddedShaders.h"

#include <utility>
#include <vector>

namespace eigenpack::gl {

namespace {

GLuint compileStage(GLenum type, const std::string& source, std::string_view stage) {
    const GLuint s = glCreateShader(type);
    const char* text = source.c_str();
    glShaderSource(s, 1, &text, nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        GLint length = 0;
        glGetShaderiv(s, GL_INFO_LOG_LENGTH, &length);
        std::vector<char> log(size_t(std::max(length, 1)), '\0');
        glGetShaderInfoLog(s, length, nullptr, log.data());
        glDeleteShader(s);
        throw Error(cat("player/shaders/reconstruct.glsl: stage ", std::string(stage),
                        " does not compile: ", std::string(log.data())));
    }
    return s;
}

GLuint link(std::initializer_list<GLuint> stages, std::string_view what) {
    const GLuint p = glCreateProgram();
    for (GLuint s : stages)
        glAttachShader(p, s);
    glLinkProgram(p);
    for (GLuint s : stages)
        glDeleteShader(s);
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        GLint length = 0;
        glGetProgramiv(p, GL_INFO_LOG_LENGTH, &length);
        std::vector<char> log(size_t(std::max(length, 1)), '\0');
        glGetProgramInfoLog(p, length, nullptr, log.data());
        glDeleteProgram(p);
        throw Error(cat("player/shaders/reconstruct.glsl: program ", std::string(what),
                        " does not link: ", std::string(log.data())));
    }
    return p;
}

} // namespace

std::string shaderSource(GlslDialect dialect, std::string_view stage, bool perChannel, bool nibble) {
    const bool computeStage = stage.ends_with("_CS");
    std::string s;
    if (dialect == GlslDialect::Es)
        s = computeStage ? "#version 310 es\n" : "#version 300 es\n";
    else
        s = computeStage ? "#version 430 core\n" : "#version 330 core\n";
    s.append("#define EP_").append(stage).append(" 1\n");
    if (perChannel) s.append("#define EP_PER_CHANNEL 1\n");
    if (nibble) s.append("#define EP_NIBBLE 1\n");
    s.append(kReconstructGlsl);
    return s;
}

GlProgram::GlProgram(GlslDialect dialect, std::string_view vertexStage, std::string_view fragmentStage,
                     bool perChannel, bool nibble) {
    const GLuint vs =
        compileStage(GL_VERTEX_SHADER, shaderSource(dialect, vertexStage, perChannel, nibble), vertexStage);
    const GLuint fs = compileStage(GL_FRAGMENT_SHADER,
                                   shaderSource(dialect, fragmentStage, perChannel, nibble), fragmentStage);
    mId = link({vs, fs}, fragmentStage);
}

GlProgram GlProgram::compute(GlslDialect dialect, std::string_view stage, bool perChannel, bool nibble) {
    GlProgram p;
    p.mId = link({compileStage(GL_COMPUTE_SHADER, shaderSource(dialect, stage, perChannel, nibble), stage)},
                 stage);
    return p;
}

GlProgram::GlProgram(GlProgram&& other) noexcept : mId(std::exchange(other.mId, 0)) {}

GlProgram& GlProgram::operator=(GlProgram&& other) noexcept {
    if (this != &other) {
        if (mId) glDeleteProgram(mId);
        mId = std::exchange(other.mId, 0);
    }
    return *this;
}

GlProgram::~GlProgram() {
    if (mId) glDeleteProgram(mId);
}

} // namespace eigenpack::gl
