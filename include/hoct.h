/* hoct: the Hybrid Octree (Boada 2004): one octree holding a compressed, multiresolution copy
 * of a 3D scan and a losslessly merged isosurface of it.
 *
 * The stages, one header each:
 *   hoct/common.h   status codes, errors, types, progress
 *   hoct/volume.h   volumes in memory, file readers and writers, phantoms
 *   hoct/tree.h     the volume encoding: min/max, nodal errors, terminal nodes, .hoct files
 *   hoct/surface.h  DiscMC, terminal surface configurations, exact rebuild
 */
#ifndef HOCT_H
#define HOCT_H
#include "hoct/common.h"
#include "hoct/volume.h"
#include "hoct/tree.h"
#include "hoct/surface.h"
#endif
