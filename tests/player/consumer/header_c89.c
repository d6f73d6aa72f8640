/* Compiled with -std=c89 -pedantic-errors: eigenpack_player.h is C89. */
#include "eigenpack/player/eigenpack_player.h"

unsigned long header_c89_version(void);
unsigned long header_c89_version(void) {
    eigenpack_pack_info info;
    eigenpack_blend blend;
    info.width = 0;
    blend.count = 0;
    return eigenpack_player_version() + (unsigned long)(info.width + blend.count);
}
