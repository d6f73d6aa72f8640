#include "eigenpack/player/gl/GlBillboard.h"

#include <vector>

namespace eigenpack::gl {

GlBillboard::GlBillboard(GlslDialect dialect) : mProgram(dialect, "QUAD_VS", "QUAD_FS", false) {
    glGenVertexArrays(1, &mVertexArray);
}

GlBillboard::~GlBillboard() {
    if (mVertexArray) glDeleteVertexArrays(1, &mVertexArray);
}

void GlBillboard::draw(GLuint imageTexture, int imageWidth, int imageHeight, const OrbitCamera& camera,
                       float viewportAspect, float halfHeight, GLuint referenceTexture,
                       float errorGain) const {
    const Mat4f vp = camera.viewProjection(viewportAspect);
    const float halfWidth = halfHeight * float(imageWidth) / float(imageHeight > 0 ? imageHeight : 1);
    const Vec3f r = camera.right(), u = camera.up();
    glUseProgram(mProgram.id());
    glUniformMatrix4fv(mProgram.uniform("uViewProjection"), 1, GL_FALSE, vp.data());
    glUniform3f(mProgram.uniform("uCenter"), 0.0f, 0.0f, 0.0f);
    glUniform3f(mProgram.uniform("uRight"), r[0] * halfWidth, r[1] * halfWidth, r[2] * halfWidth);
    glUniform3f(mProgram.uniform("uUp"), u[0] * halfHeight, u[1] * halfHeight, u[2] * halfHeight);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, imageTexture);
    glUniform1i(mProgram.uniform("uImageTexture"), 0);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, referenceTexture ? referenceTexture : imageTexture);
    glUniform1i(mProgram.uniform("uReference"), 1);
    glActiveTexture(GL_TEXTURE0);
    glUniform1f(mProgram.uniform("uErrorOverlay"), referenceTexture ? errorGain : 0.0f);
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA); // premultiplied
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glBindVertexArray(mVertexArray);
    glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
    glDisable(GL_BLEND);
}

namespace {

constexpr int kGridHalfExtent = 24; // world units either side of the origin
constexpr GLsizei kPlaneVertices = 6;

} // namespace

GlGround::GlGround(GlslDialect dialect) : mProgram(dialect, "GRID_VS", "GRID_FS", false) {
    // A plane at y = 0 (moved to groundY by the matrix) and lines every unit across it.
    const float e = float(kGridHalfExtent);
    std::vector<float> v = {-e, 0, -e, e, 0, -e, e, 0, e, -e, 0, -e, e, 0, e, -e, 0, e};
    for (int i = -kGridHalfExtent; i <= kGridHalfExtent; ++i) {
        const float f = float(i);
        v.insert(v.end(), {f, 0, -e, f, 0, e, -e, 0, f, e, 0, f});
    }
    mLineVertices = GLsizei(v.size() / 3) - kPlaneVertices;
    glGenVertexArrays(1, &mVertexArray);
    glGenBuffers(1, &mVertexBuffer);
    glBindVertexArray(mVertexArray);
    glBindBuffer(GL_ARRAY_BUFFER, mVertexBuffer);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(v.size() * sizeof(float)), v.data(), GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float), nullptr);
    glBindVertexArray(0);
}

GlGround::~GlGround() {
    if (mVertexBuffer) glDeleteBuffers(1, &mVertexBuffer);
    if (mVertexArray) glDeleteVertexArrays(1, &mVertexArray);
}

void GlGround::draw(const OrbitCamera& camera, float viewportAspect, float groundY) const {
    Mat4f lift{};
    lift[0] = lift[5] = lift[10] = lift[15] = 1.0f;
    lift[13] = groundY;
    const Mat4f vp = multiply(camera.viewProjection(viewportAspect), lift);
    glClearColor(0.30f, 0.34f, 0.40f, 1.0f); // sky
    glClear(GL_COLOR_BUFFER_BIT);
    glUseProgram(mProgram.id());
    glUniformMatrix4fv(mProgram.uniform("uViewProjection"), 1, GL_FALSE, vp.data());
    glDisable(GL_BLEND);
    glDisable(GL_DEPTH_TEST);
    glBindVertexArray(mVertexArray);
    glUniform4f(mProgram.uniform("uColor"), 0.17f, 0.18f, 0.19f, 1.0f);
    glDrawArrays(GL_TRIANGLES, 0, kPlaneVertices);
    glUniform4f(mProgram.uniform("uColor"), 0.42f, 0.44f, 0.47f, 1.0f);
    glDrawArrays(GL_LINES, kPlaneVertices, mLineVertices);
    glBindVertexArray(0);
}

} // namespace eigenpack::gl
