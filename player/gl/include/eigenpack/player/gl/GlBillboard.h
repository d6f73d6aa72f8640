// Draws a reconstructed pack image as a camera-facing quad at the volume's place (centred on the
// origin), composited over whatever is in the framebuffer with premultiplied-alpha blending
// (ONE, ONE_MINUS_SRC_ALPHA); optionally an error overlay against a reference texture.
// Needs a current GL 3.3 core context; owns its program and vertex array.
#pragma once

#include "eigenpack/player/gl/GlApi.h"
#include "eigenpack/player/gl/GlProgram.h"
#include "eigenpack/player/gl/OrbitCamera.h"

namespace eigenpack::gl {

class GlBillboard {
  public:
    explicit GlBillboard(GlslDialect dialect = GlslDialect::DesktopCore);
    GlBillboard(const GlBillboard&) = delete;
    GlBillboard& operator=(const GlBillboard&) = delete;
    ~GlBillboard();

    // halfHeight: world units from the centre to the image's top edge (the width follows the
    // image's aspect). errorGain > 0 with a reference texture: show |image - reference| * gain.
    void draw(GLuint imageTexture, int imageWidth, int imageHeight, const OrbitCamera& camera,
              float viewportAspect, float halfHeight, GLuint referenceTexture = 0,
              float errorGain = 0.0f) const;

  private:
    GlProgram mProgram;
    GLuint mVertexArray = 0;
};

// The background: a sky colour and a ground plane with a 1-unit grid at y = groundY, drawn as
// geometry (cheap on software rasterisers).
class GlGround {
  public:
    explicit GlGround(GlslDialect dialect = GlslDialect::DesktopCore);
    GlGround(const GlGround&) = delete;
    GlGround& operator=(const GlGround&) = delete;
    ~GlGround();
    void draw(const OrbitCamera& camera, float viewportAspect, float groundY) const;

  private:
    GlProgram mProgram;
    GLuint mVertexArray = 0;
    GLuint mVertexBuffer = 0;
    GLsizei mLineVertices = 0;
};

} // namespace eigenpack::gl
