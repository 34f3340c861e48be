/* The OpenGL renderer's headless EGL context (gl_egl.h). Built only with OpenGL
 * (HOCT_HAVE_GL); gl.c answers 'built without OpenGL' otherwise. */
#ifdef HOCT_HAVE_GL
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <string.h>
#include "render/gl_egl.h"

/* EGL displays are one per platform and device, shared by every context of the process: a
 * display once initialised stays so (eglTerminate would pull it from under another renderer
 * of the process, and unloading Mesa's driver loses a few of its allocations, which
 * LeakSanitizer reports). Closing a renderer destroys its context and surface only. */

static int has_ext(const char *list, const char *name) {
  if (!list) return 0;
  size_t n = strlen(name);
  for (const char *p = list; (p = strstr(p, name)) != NULL; p += n)
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == 0)) return 1;
  return 0;
}

static const char *egl_error_name(EGLint e) {
  switch (e) {
  case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
  case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
  case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
  case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
  case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
  case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
  case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
  case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
  case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
  case EGL_BAD_SURFACE: return "EGL_BAD_SURFACE";
  default: return "an EGL error";
  }
}

/* Initialises display dpy and makes a 3.3 core context on it; 0 on failure (why set). */
static int try_display(EGLDisplay dpy, render_egl *e, const char **why, EGLint *code) {
  EGLint major = 0, minor = 0;
  if (dpy == EGL_NO_DISPLAY) { *why = "no display"; *code = eglGetError(); return 0; }
  if (!eglInitialize(dpy, &major, &minor)) {
    *why = "eglInitialize failed";
    *code = eglGetError();
    return 0;
  }
  if (!eglBindAPI(EGL_OPENGL_API)) {
    *why = "the EGL driver has no desktop OpenGL";
    *code = eglGetError();
    return 0;
  }
  const char *ext = eglQueryString(dpy, EGL_EXTENSIONS);
  const EGLint ctx_attr[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3,
                             EGL_CONTEXT_OPENGL_PROFILE_MASK,
                             EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  EGLConfig cfg = (EGLConfig)0;
  int configless = has_ext(ext, "EGL_KHR_no_config_context") ||
                   has_ext(ext, "EGL_MESA_configless_context");
  int surfaceless = has_ext(ext, "EGL_KHR_surfaceless_context");
  if (!configless || !surfaceless) {
    const EGLint cfg_attr[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
                               EGL_OPENGL_BIT, EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8,
                               EGL_BLUE_SIZE, 8, EGL_ALPHA_SIZE, 8, EGL_NONE};
    EGLint n = 0;
    if (!eglChooseConfig(dpy, cfg_attr, &cfg, 1, &n) || n < 1) {
      *why = "no EGL config for desktop OpenGL";
      *code = eglGetError();
      return 0;
    }
    configless = 0;
  }
  EGLContext ctx = eglCreateContext(dpy, configless ? (EGLConfig)0 : cfg, EGL_NO_CONTEXT,
                                    ctx_attr);
  if (ctx == EGL_NO_CONTEXT) {
    *why = "no OpenGL 3.3 core context";
    *code = eglGetError();
    return 0;
  }
  EGLSurface surf = EGL_NO_SURFACE;
  if (!surfaceless) {
    const EGLint pb[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
    surf = eglCreatePbufferSurface(dpy, cfg, pb);
    if (surf == EGL_NO_SURFACE) {
      *why = "no pbuffer surface";
      *code = eglGetError();
      eglDestroyContext(dpy, ctx);
      return 0;
    }
  }
  if (!eglMakeCurrent(dpy, surf, surf, ctx)) {
    *why = "eglMakeCurrent failed";
    *code = eglGetError();
    if (surf != EGL_NO_SURFACE) eglDestroySurface(dpy, surf);
    eglDestroyContext(dpy, ctx);
    return 0;
  }
  e->display = dpy, e->context = ctx, e->surface = surf;
  return 1;
}

hoct_status render_egl_open(render_egl *e, hoct_error *err) {
  memset(e, 0, sizeof *e);
  const char *client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!client || !has_ext(client, "EGL_EXT_platform_base"))
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED,
                     "render: no EGL device (no EGL driver with platform displays: install "
                     "Mesa's libegl-mesa0 and libgl1-mesa-dri, or a GPU driver)");
  PFNEGLGETPLATFORMDISPLAYEXTPROC get_display =
      (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
  if (!get_display)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "render: no EGL device (no eglGetPlatformDisplayEXT)");
  const char *why = "no EGL device";
  EGLint code = EGL_SUCCESS;
  /* 1. a GPU through the device platform; 2. Mesa's surfaceless platform; 3. any device */
  EGLDeviceEXT devs[16];
  EGLint ndev = 0;
  PFNEGLQUERYDEVICESEXTPROC query_devices = NULL;
  PFNEGLQUERYDEVICESTRINGEXTPROC device_string = NULL;
  if (has_ext(client, "EGL_EXT_device_enumeration") && has_ext(client, "EGL_EXT_platform_device")) {
    query_devices = (PFNEGLQUERYDEVICESEXTPROC)eglGetProcAddress("eglQueryDevicesEXT");
    device_string = (PFNEGLQUERYDEVICESTRINGEXTPROC)eglGetProcAddress("eglQueryDeviceStringEXT");
    if (!query_devices || !query_devices(16, devs, &ndev)) ndev = 0;
  }
  for (int pass = 0; pass < 2; pass++)
    for (EGLint i = 0; i < ndev; i++) {
      const char *dext = device_string ? device_string(devs[i], EGL_EXTENSIONS) : NULL;
      int software = has_ext(dext, "EGL_MESA_device_software");
      if (software != pass) continue;
      if (pass == 1 && has_ext(client, "EGL_MESA_platform_surfaceless")) {
        EGLDisplay dpy = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL);
        if (try_display(dpy, e, &why, &code)) {
          strcpy(e->platform, "surfaceless");
          return HOCT_OK;
        }
      }
      EGLDisplay dpy = get_display(EGL_PLATFORM_DEVICE_EXT, devs[i], NULL);
      if (try_display(dpy, e, &why, &code)) {
        strcpy(e->platform, software ? "software device" : "device");
        return HOCT_OK;
      }
    }
  if (has_ext(client, "EGL_MESA_platform_surfaceless")) {
    EGLDisplay dpy = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL);
    if (try_display(dpy, e, &why, &code)) {
      strcpy(e->platform, "surfaceless");
      return HOCT_OK;
    }
  }
  if (code != EGL_SUCCESS)
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "render: no EGL device (%s: %s)", why,
                     egl_error_name(code));
  return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "render: no EGL device (%s)", why);
}

hoct_status render_egl_current(render_egl *e, hoct_error *err) {
  if (eglGetCurrentContext() == (EGLContext)e->context) return HOCT_OK;
  if (!eglMakeCurrent(e->display, e->surface, e->surface, e->context))
    return hoct_fail(err, HOCT_ERR_UNSUPPORTED, "render: eglMakeCurrent failed (%s)",
                     egl_error_name(eglGetError()));
  return HOCT_OK;
}

void render_egl_close(render_egl *e) {
  if (!e || !e->display) return;
  eglMakeCurrent(e->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  if (e->surface) eglDestroySurface(e->display, e->surface);
  eglDestroyContext(e->display, e->context);
  eglReleaseThread();
  memset(e, 0, sizeof *e);
}
#else
typedef int render_gl_egl_unused; /* an empty file is not ISO C */
#endif
