/* test_scene_json.c: the scene JSON reader's messages, word for word: for each input with
 * one problem, hoct_scene_parse refuses it with HOCT_ERR_FORMAT and exactly this message
 * (written down from the reader before it became table-driven, so that the rewrite keeps
 * them), and leaves the scene as it was; two good scenes set every member they name. */
#include <string.h>
#include "testutil.h"

static const struct {
  const char *json, *msg;
} cases[] = {
    {"{\"camera\": {\"fov\": 200}}",
     "t.json: camera.fov: want a number in (0, 170], got 200"},
    {"{\"camera\": {\"fov\": 170}}",
     "t.json: camera.fov: want a number in (0, 170), got 170"},
    {"{\"camera\": {\"fov\": 0}}",
     "t.json: camera.fov: want a number in (0, 170], got 0"},
    {"{\"camera\": {\"fov\": \"x\"}}",
     "t.json: camera.fov: want a number in (0, 170], got \"x\""},
    {"{\"camera\": {\"azimut\": 20}}",
     "t.json: camera.azimut: unknown member (want azimuth, elevation, distance, fov, zoom, up, projection)"},
    {"{\"camera\": {\"distance\": \"far\"}}",
     "t.json: camera.distance: want a number in (1, 1e+06], got \"far\""},
    {"{\"camera\": {\"distance\": 1}}",
     "t.json: camera.distance: want a number in (1, 1e+06], got 1"},
    {"{\"camera\": {\"distance\": 0.5}}",
     "t.json: camera.distance: want a number in (1, 1e+06], got 0.5"},
    {"{\"camera\": {\"elevation\": 91}}",
     "t.json: camera.elevation: want a number in [-90, 90], got 91"},
    {"{\"camera\": {\"azimuth\": 1e7}}",
     "t.json: camera.azimuth: want a number in [-1e+06, 1e+06], got 1e+07"},
    {"{\"camera\": {\"zoom\": 0}}",
     "t.json: camera.zoom: want a number in (0, 1e+06], got 0"},
    {"{\"camera\": {\"up\": [0, 0, 0]}}",
     "t.json: camera.up: want a non-zero vector"},
    {"{\"camera\": {\"up\": [0, 0]}}",
     "t.json: camera.up: want an array of 3 numbers in [-1e+06, 1e+06], got an array of 2"},
    {"{\"camera\": {\"up\": [0, \"a\", 1]}}",
     "t.json: camera.up: want an array of 3 numbers in [-1e+06, 1e+06], got \"a\""},
    {"{\"camera\": {\"up\": 3}}",
     "t.json: camera.up: want an array of 3 numbers in [-1e+06, 1e+06], got 3"},
    {"{\"camera\": {\"projection\": \"fisheye\"}}",
     "t.json: camera.projection: want \"perspective\" or \"orthographic\", got \"fisheye\""},
    {"{\"camera\": {\"projection\": 1}}",
     "t.json: camera.projection: want \"perspective\" or \"orthographic\", got 1"},
    {"{\"camera\": 5}",
     "t.json: camera: want an object, got 5"},
    {"{\"camera\": []}",
     "t.json: camera: want an object, got an array of 0"},
    {"{\"image\": {\"width\": 64}}",
     "t.json: image.height: missing"},
    {"{\"image\": {\"height\": 64}}",
     "t.json: image.width: missing"},
    {"{\"image\": {\"width\": 0, \"height\": 10}}",
     "t.json: image.width: want a number in [1, 16384], got 0"},
    {"{\"image\": {\"width\": 10.5, \"height\": 10}}",
     "t.json: image.width: want a whole number, got 10.5"},
    {"{\"image\": {\"width\": 10, \"height\": 10.5}}",
     "t.json: image.height: want a whole number, got 10.5"},
    {"{\"image\": {\"width\": 100000, \"height\": 100000}}",
     "t.json: image.width: want a number in [1, 16384], got 100000"},
    {"{\"image\": {\"width\": 16384, \"height\": 16384}}",
     "t.json: image: 16384 x 16384 pixels is more than 67108864"},
    {"{\"image\": {\"width\": 10, \"height\": 10, \"depth\": 3}}",
     "t.json: image.depth: unknown member (want width, height)"},
    {"{\"image\": \"big\"}",
     "t.json: image: want an object, got \"big\""},
    {"{\"mode\": \"xray\"}",
     "t.json: mode: want \"hybrid\", \"volume\" or \"surface\", got \"xray\""},
    {"{\"mode\": 3}",
     "t.json: mode: want \"hybrid\", \"volume\" or \"surface\", got 3"},
    {"{\"mode\": \"volume\", \"iso\": \"a\"}",
     "t.json: iso: want a number in [-1e+300, 1e+300], got \"a\""},
    {"{\"iso\": 1e301}",
     "t.json: iso: want a number in [-1e+300, 1e+300], got 1e+301"},
    {"{\"lights\": [{\"color\": [1, 1, 1]}]}",
     "t.json: lights[0].direction: missing"},
    {"{\"lights\": []}",
     "t.json: lights: want an array of 1 or 2 lights, got an array of 0"},
    {"{\"lights\": [1]}",
     "t.json: lights[0]: want an object, got 1"},
    {"{\"lights\": [{\"direction\": [0, 0, 0]}]}",
     "t.json: lights[0].direction: want a non-zero vector"},
    {"{\"lights\": [{\"direction\": [0, 0, 1], \"color\": [2, 0, 0]}]}",
     "t.json: lights[0].color: want an array of 3 numbers in [0, 1], got 2"},
    {"{\"lights\": [{\"direction\": [0, 0, 1], \"intensity\": 101}]}",
     "t.json: lights[0].intensity: want a number in [0, 100], got 101"},
    {"{\"lights\": [{\"direction\": [0, 0, 1]}, {\"direction\": [1, 0, 0], \"spot\": 1}]}",
     "t.json: lights[1].spot: unknown member (want direction, color, intensity)"},
    {"{\"lights\": [{\"direction\": [0, 0, 1]}, {\"direction\": [1, 0, 0]}, {\"direction\": [1, 0, 0]}]}",
     "t.json: lights: want an array of 1 or 2 lights, got an array of 3"},
    {"{\"lights\": {\"direction\": [0, 0, 1]}}",
     "t.json: lights: want an array of 1 or 2 lights, got an object"},
    {"{\"material\": {\"opacity\": 2}}",
     "t.json: material.opacity: want a number in [0, 1], got 2"},
    {"{\"material\": {\"color\": [1, 1]}}",
     "t.json: material.color: want an array of 3 numbers in [0, 1], got an array of 2"},
    {"{\"material\": {\"ambient\": -1}}",
     "t.json: material.ambient: want a number in [0, 100], got -1"},
    {"{\"material\": {\"diffuse\": 101}}",
     "t.json: material.diffuse: want a number in [0, 100], got 101"},
    {"{\"material\": {\"specular\": \"a\"}}",
     "t.json: material.specular: want a number in [0, 100], got \"a\""},
    {"{\"material\": {\"shininess\": 0.5}}",
     "t.json: material.shininess: want a number in [1, 10000], got 0.5"},
    {"{\"material\": {\"gloss\": 1}}",
     "t.json: material.gloss: unknown member (want color, opacity, ambient, diffuse, specular, shininess)"},
    {"{\"material\": 1}",
     "t.json: material: want an object, got 1"},
    {"{\"background\": [0, 0, 0]}",
     "t.json: background: want an array of 4 numbers in [0, 1], got an array of 3"},
    {"{\"background\": [0, 0, 0, 2]}",
     "t.json: background: want an array of 4 numbers in [0, 1], got 2"},
    {"{\"normals\": \"smooth\"}",
     "t.json: normals: want \"gradient\" or \"flat\", got \"smooth\""},
    {"{\"normals\": true}",
     "t.json: normals: want \"gradient\" or \"flat\", got true"},
    {"{\"frobnicate\": 1}",
     "t.json: frobnicate: unknown member (want camera, image, mode, iso, transfer_function, material, lights, background, normals)"},
    {"{\"transfer_function\": {\"points\": []}}",
     "t.json: transfer_function.points: no points"},
    {"{\"camera\": ",
     "t.json: not valid JSON (near byte 10)"},
    {"[1, 2]",
     "t.json: (top): want a JSON object, got an array of 2"},
};

int main(void) {
  hoct_error err;
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    hoct_scene s, before;
    hoct_scene_init(&s);
    memcpy(&before, &s, sizeof s);
    memset(&err, 0, sizeof err);
    hoct_status st = hoct_scene_parse(cases[i].json, strlen(cases[i].json), "t.json", NULL, &s,
                                      &err);
    CHECKF(st == HOCT_ERR_FORMAT, "%s: status %s", cases[i].json, hoct_status_name(st));
    CHECKF(strcmp(err.msg, cases[i].msg) == 0, "%s:\n  got  %s\n  want %s", cases[i].json,
           err.msg, cases[i].msg);
    CHECKF(memcmp(&s, &before, sizeof s) == 0, "%s: the scene changed", cases[i].json);
  }
  const char *good =
      "{\"camera\": {\"azimuth\": 10, \"elevation\": -5, \"distance\": 2, \"fov\": 40, "
      "\"projection\": \"orthographic\", \"up\": [0, 1, 0], \"zoom\": 2}, \"image\": "
      "{\"width\": 64, \"height\": 32}, \"mode\": \"surface\", \"iso\": 12.5, \"material\": "
      "{\"color\": [1, 0, 0], \"opacity\": 0.5, \"ambient\": 0.1, \"diffuse\": 0.2, "
      "\"specular\": 0.3, \"shininess\": 5}, \"lights\": [{\"direction\": [0, 1, 1]}, "
      "{\"direction\": [1, 0, 0], \"intensity\": 0.5, \"color\": [0.5, 0.25, 0.125]}], "
      "\"background\": [1, 1, 1, 0], \"normals\": \"flat\"}";
  hoct_scene s;
  hoct_scene_init(&s);
  REQUIRE_OK(hoct_scene_parse(good, strlen(good), "good.json", NULL, &s, &err), err);
  const hoct_camera *c = &s.camera;
  CHECK(c->azimuth == 10 && c->elevation == -5 && c->distance == 2 && c->fov == 40);
  CHECK(c->projection == HOCT_ORTHOGRAPHIC && c->zoom == 2);
  CHECK(c->up[0] == 0 && c->up[1] == 1 && c->up[2] == 0);
  CHECK(s.width == 64 && s.height == 32 && s.mode == HOCT_RENDER_SURFACE && s.iso == 12.5);
  const hoct_material *m = &s.material;
  CHECK(m->color[0] == 1 && m->color[1] == 0 && m->color[2] == 0 && m->opacity == 0.5);
  CHECK(m->ambient == 0.1 && m->diffuse == 0.2 && m->specular == 0.3 && m->shininess == 5);
  CHECK(s.lights == 2 && s.light[0].direction[2] == 1 && s.light[0].intensity == 1);
  CHECK(s.light[0].color[0] == 1 && s.light[0].color[1] == 1 && s.light[0].color[2] == 1);
  CHECK(s.light[1].direction[0] == 1 && s.light[1].intensity == 0.5);
  CHECK(s.light[1].color[0] == 0.5 && s.light[1].color[1] == 0.25 && s.light[1].color[2] == 0.125);
  CHECK(s.background[0] == 1 && s.background[3] == 0 && s.normals == HOCT_NORMALS_FLAT);
  const char *words = "{\"mode\": \"hybrid\", \"normals\": \"gradient\", \"camera\": "
                      "{\"projection\": \"perspective\"}}";
  REQUIRE_OK(hoct_scene_parse(words, strlen(words), "words.json", NULL, &s, &err), err);
  CHECK(s.mode == HOCT_RENDER_HYBRID && s.normals == HOCT_NORMALS_GRADIENT);
  CHECK(s.camera.projection == HOCT_PERSPECTIVE && s.width == 64); /* the rest kept */
  printf("%zu refusals word for word, two good scenes read\n", sizeof cases / sizeof cases[0]);
  return hoct_test_done("test_scene_json");
}
