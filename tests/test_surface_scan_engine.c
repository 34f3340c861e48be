/* test_surface_scan_engine.c: the surface-encoding checks of test_surface_util.h on the shared
 * scan engine at its README isovalues 70 and 190 (skips when the data is absent). */
#include "test_surface_util.h"

int main(void) { return tsu_scan_main("test_surface_scan_engine", 70, 190); }
