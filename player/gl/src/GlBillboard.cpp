#include "eigenpack/player/gl/GlBillboard.h"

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

GlGround::GlGround(GlslDialect dialect) : mProgram(dialect, "GROUND_VS", "GROUND_FS", false) {
    glGenVertexArrays(1, &mVertexArray);
}

GlGround::~GlGround() {
    if (mVertexArray) glDeleteVertexArrays(1, &mVertexArray);
}

void GlGround::draw(const OrbitCamera& camera, float viewportAspect, float groundY) const {
    const Mat4f inv = inverse(camera.viewProjection(viewportAspect));
    const Vec3f e = camera.eye();
    glUseProgram(mProgram.id());
    glUniformMatrix4fv(mProgram.uniform("uInverseViewProjection"), 1, GL_FALSE, inv.data());
    glUniform3f(mProgram.uniform("uEye"), e[0], e[1], e[2]);
    glUniform1f(mProgram.uniform("uGroundY"), groundY);
    glDisable(GL_BLEND);
    glDisable(GL_DEPTH_TEST);
    glBindVertexArray(mVertexArray);
    glDrawArrays(GL_TRIANGLES, 0, 3);
}

} // namespace eigenpack::gl
