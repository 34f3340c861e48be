/* gl_egl.h: the OpenGL renderer's headless context (gl_egl.c), private to gl.c.
 *
 * An OpenGL 3.3 core context with no window: EGL's device platform on a GPU (the first
 * device that is not Mesa's software one), else Mesa's surfaceless platform (llvmpipe where
 * there is no GPU), else the software device. Drawing goes to a framebuffer object. */
#ifndef RENDER_GL_EGL_H
#define RENDER_GL_EGL_H

#include "hoct/common.h"

typedef struct render_egl {
  void *display;         /* EGLDisplay */
  void *context;         /* EGLContext */
  void *surface;         /* EGLSurface: a 1 x 1 pbuffer where surfaceless contexts are not
                            supported, else EGL_NO_SURFACE */
  char platform[32];     /* "device", "surfaceless" or "software device" */
} render_egl;

/* Opens a context and makes it current on the calling thread; HOCT_ERR_UNSUPPORTED with a
 * one-line reason when there is no EGL, no display or no OpenGL 3.3 core context. */
hoct_status render_egl_open(render_egl *e, hoct_error *err);
/* Makes e current on the calling thread (a renderer used from another thread). */
hoct_status render_egl_current(render_egl *e, hoct_error *err);
void render_egl_close(render_egl *e);

#endif
