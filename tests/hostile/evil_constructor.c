/* A library that leaves a marker file the moment it is loaded (tests/test_hostile.py):
 * if the importer ever dlopens a library named by a hostile modelIdentifier, the marker
 * shows it. MARKER is the marker's path, given with -D at compile time. */
#include <stdio.h>

__attribute__((constructor)) static void loaded(void) {
    FILE *f = fopen(MARKER, "w");
    if (f) {
        fputs("loaded\n", f);
        fclose(f);
    }
}
