// The GL API this library is written against: core-profile prototypes from <GL/glcorearb.h>,
// resolved at link time (Linux: libGL / libOpenGL export every core entry point, so no loader).
// Include this instead of <GL/gl.h>; with GLFW define GLFW_INCLUDE_NONE first.
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/glcorearb.h>
