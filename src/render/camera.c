/* One view: the orbit camera's frame, pixel rays and projection, in index space. */
#include <math.h>
#include <string.h>
#include "render/render_internal.h"

static void mul3(const double m[3][3], const double x[3], double y[3]) {
  for (int r = 0; r < 3; r++) y[r] = m[r][0] * x[0] + m[r][1] * x[1] + m[r][2] * x[2];
}

static void normalize(double v[3]) {
  double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (n > 0) v[0] /= n, v[1] /= n, v[2] /= n;
}

static void cross(const double a[3], const double b[3], double c[3]) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

void render_index_to_world(const render_view *v, const double p[3], double w[3]) {
  mul3(v->m, p, w);
  for (int i = 0; i < 3; i++) w[i] += v->origin[i];
}

void render_normal_to_world(const render_view *v, const double n[3], double w[3]) {
  for (int r = 0; r < 3; r++) w[r] = v->minv[0][r] * n[0] + v->minv[1][r] * n[1] + v->minv[2][r] * n[2];
  normalize(w);
}

void render_view_setup(const hoct_render_data *d, const hoct_scene *sc, render_view *v) {
  memset(v, 0, sizeof *v);
  memcpy(v->m, d->m, sizeof v->m);
  memcpy(v->minv, d->minv, sizeof v->minv);
  memcpy(v->origin, d->origin, sizeof v->origin);
  v->width = sc->width, v->height = sc->height;
  v->aspect = (double)sc->width / sc->height;
  v->projection = sc->camera.projection;
  /* bounding sphere of the index box [0, dims - 1] in world space */
  double lo[3], hi[3];
  for (int i = 0; i < 3; i++) lo[i] = INFINITY, hi[i] = -INFINITY;
  for (int c = 0; c < 8; c++) {
    double p[3] = {(c & 1) ? (double)(d->dims[0] - 1) : 0, (c & 2) ? (double)(d->dims[1] - 1) : 0,
                   (c & 4) ? (double)(d->dims[2] - 1) : 0}, w[3];
    render_index_to_world(v, p, w);
    for (int i = 0; i < 3; i++) {
      if (w[i] < lo[i]) lo[i] = w[i];
      if (w[i] > hi[i]) hi[i] = w[i];
    }
  }
  double r2 = 0;
  for (int i = 0; i < 3; i++) {
    v->centre[i] = 0.5 * (lo[i] + hi[i]);
    r2 += 0.25 * (hi[i] - lo[i]) * (hi[i] - lo[i]);
  }
  v->radius = sqrt(r2) > 0 ? sqrt(r2) : 1;
  const double deg = 3.14159265358979323846 / 180;
  double az = sc->camera.azimuth * deg, el = sc->camera.elevation * deg;
  double dist = sc->camera.distance * v->radius;
  /* the orbit's frame: u up, x' and y' = u x x' around it */
  double u[3] = {sc->camera.up[0], sc->camera.up[1], sc->camera.up[2]};
  normalize(u);
  double x[3] = {1, 0, 0};
  if (fabs(u[0]) > 0.9999) x[0] = 0, x[1] = 1;
  double ux = x[0] * u[0] + x[1] * u[1] + x[2] * u[2];
  for (int i = 0; i < 3; i++) x[i] -= ux * u[i];
  normalize(x);
  double y[3];
  cross(u, x, y);
  double dir[3];
  for (int i = 0; i < 3; i++) dir[i] = cos(el) * cos(az) * x[i] + cos(el) * sin(az) * y[i] + sin(el) * u[i];
  for (int i = 0; i < 3; i++) {
    v->eye[i] = v->centre[i] + dist * dir[i];
    v->fwd[i] = -dir[i];
  }
  double upref[3] = {u[0], u[1], u[2]};
  if (fabs(v->fwd[0] * u[0] + v->fwd[1] * u[1] + v->fwd[2] * u[2]) > 0.9999) {
    /* looking along up: y' is up on the image */
    memcpy(upref, y, sizeof y);
  }
  cross(v->fwd, upref, v->right);
  normalize(v->right);
  cross(v->right, v->fwd, v->up);
  normalize(v->up);
  double t = tan(sc->camera.fov * deg / 2) / sc->camera.zoom;
  v->tan_half = t;
  v->half_h = dist * t;
  v->half_w = v->half_h * v->aspect;
  double e[3];
  for (int i = 0; i < 3; i++) e[i] = v->eye[i] - v->origin[i];
  mul3(v->minv, e, v->eye_index);
  mul3(v->minv, v->fwd, v->fwd_index);
}

void render_view_ray(const render_view *v, int px, int py, double o[3], double dir[3],
                     double dir_world[3]) {
  double x = 2.0 * (px + 0.5) / v->width - 1, y = 1 - 2.0 * (py + 0.5) / v->height;
  double ow[3], dw[3];
  if (v->projection == HOCT_PERSPECTIVE) {
    for (int i = 0; i < 3; i++) {
      ow[i] = v->eye[i];
      dw[i] = v->fwd[i] + x * v->tan_half * v->aspect * v->right[i] + y * v->tan_half * v->up[i];
    }
    normalize(dw);
  } else {
    for (int i = 0; i < 3; i++) {
      ow[i] = v->eye[i] + x * v->half_w * v->right[i] + y * v->half_h * v->up[i];
      dw[i] = v->fwd[i];
    }
  }
  for (int i = 0; i < 3; i++) ow[i] -= v->origin[i];
  mul3(v->minv, ow, o);
  mul3(v->minv, dw, dir);
  memcpy(dir_world, dw, sizeof dw);
}

void render_view_project(const render_view *v, const double p[3], double s[3]) {
  double w[3];
  render_index_to_world(v, p, w);
  double r[3] = {w[0] - v->eye[0], w[1] - v->eye[1], w[2] - v->eye[2]};
  double xv = r[0] * v->right[0] + r[1] * v->right[1] + r[2] * v->right[2];
  double yv = r[0] * v->up[0] + r[1] * v->up[1] + r[2] * v->up[2];
  double zv = r[0] * v->fwd[0] + r[1] * v->fwd[1] + r[2] * v->fwd[2];
  double nx, ny;
  if (v->projection == HOCT_PERSPECTIVE) {
    double z = zv > 1e-12 ? zv : 1e-12;
    nx = xv / (z * v->tan_half * v->aspect);
    ny = yv / (z * v->tan_half);
  } else {
    nx = xv / v->half_w;
    ny = yv / v->half_h;
  }
  s[0] = (nx + 1) * 0.5 * v->width;
  s[1] = (1 - ny) * 0.5 * v->height;
  s[2] = zv;
}

void render_view_matrix(const render_view *v, float mvp[16]) {
  /* view: rows right, up, -fwd; then the projection; then index -> world */
  double dist = 0;
  for (int i = 0; i < 3; i++) dist += (v->eye[i] - v->centre[i]) * (v->eye[i] - v->centre[i]);
  dist = sqrt(dist);
  double n = dist - v->radius * 1.01, f = dist + v->radius * 1.01;
  if (n < 1e-6 * f) n = 1e-6 * f;
  double V[4][4] = {{0}}, P[4][4] = {{0}}, M[4][4] = {{0}}, PV[4][4], R[4][4];
  for (int i = 0; i < 3; i++) {
    V[0][i] = v->right[i], V[1][i] = v->up[i], V[2][i] = -v->fwd[i];
  }
  for (int r = 0; r < 3; r++) {
    V[r][3] = -(V[r][0] * v->eye[0] + V[r][1] * v->eye[1] + V[r][2] * v->eye[2]);
  }
  V[3][3] = 1;
  if (v->projection == HOCT_PERSPECTIVE) {
    P[0][0] = 1 / (v->tan_half * v->aspect);
    P[1][1] = 1 / v->tan_half;
    P[2][2] = -(f + n) / (f - n);
    P[2][3] = -2 * f * n / (f - n);
    P[3][2] = -1;
  } else {
    P[0][0] = 1 / v->half_w;
    P[1][1] = 1 / v->half_h;
    P[2][2] = -2 / (f - n);
    P[2][3] = -(f + n) / (f - n);
    P[3][3] = 1;
  }
  for (int r = 0; r < 3; r++) {
    for (int c = 0; c < 3; c++) M[r][c] = v->m[r][c];
    M[r][3] = v->origin[r];
  }
  M[3][3] = 1;
  for (int r = 0; r < 4; r++)
    for (int c = 0; c < 4; c++) {
      PV[r][c] = 0;
      for (int k = 0; k < 4; k++) PV[r][c] += P[r][k] * V[k][c];
    }
  for (int r = 0; r < 4; r++)
    for (int c = 0; c < 4; c++) {
      R[r][c] = 0;
      for (int k = 0; k < 4; k++) R[r][c] += PV[r][k] * M[k][c];
    }
  for (int c = 0; c < 4; c++)
    for (int r = 0; r < 4; r++) mvp[c * 4 + r] = (float)R[r][c];
}

void render_view_light(const render_view *v, const double cam[3], double w[3]) {
  double n = 0;
  for (int c = 0; c < 3; c++) {
    w[c] = cam[0] * v->right[c] + cam[1] * v->up[c] - cam[2] * v->fwd[c];
    n += w[c] * w[c];
  }
  n = sqrt(n);
  for (int c = 0; c < 3; c++) w[c] /= n;
}
