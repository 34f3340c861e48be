/* hoct: the Hybrid Octree (Boada 2004): one octree holding a compressed, multiresolution copy
 * of a 3D scan and a losslessly merged isosurface of it.
 *
 * The stages, one header each:
 *   hoct/common.h   status codes, errors, types, progress
 *   hoct/volume.h   volumes in memory, file readers and writers, phantoms
 *   hoct/slab.h     reading a volume file slab by slab, in bounded memory
 *   hoct/tree.h     the volume encoding: min/max, nodal errors, terminal nodes, .hoct files
 *   hoct/focus.h    focus boxes and ranges, focus files, importance
 *   hoct/surface.h  DiscMC, terminal surface configurations, exact rebuild, the surface
 *                   encoding on the octree (extraction, merging, stored encodings)
 *   hoct/mesh.h     meshes out: global coplanar merge, triangulation, PLY/OBJ/STL
 *   hoct/cut.h      multiresolution: cut selection, texture bricks
 *   hoct/render.h   rendering: scenes, transfer functions, the bricks and the surface in
 *                   depth order (CPU reference renderer), PNG out
 */
#ifndef HOCT_H
#define HOCT_H
#include "hoct/common.h"
#include "hoct/volume.h"
#include "hoct/slab.h"
#include "hoct/tree.h"
#include "hoct/focus.h"
#include "hoct/surface.h"
#include "hoct/mesh.h"
#include "hoct/cut.h"
#include "hoct/render.h"
#endif
