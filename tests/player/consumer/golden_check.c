/* golden_check DATA_DIR: opens every pack listed in DATA_DIR/golden-packs.txt through the C API,
 * reconstructs the listed stored view and blended direction (RGBA8, CPU SIMD path, fp16 runtime
 * basis) and compares them with the stored reference images: at most 2/255 per channel (the fp16
 * basis' tolerance). Prints one line per pack; exit status 1 on any mismatch or error. */
#include "eigenpack/player/eigenpack_player.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static unsigned char* readFile(const char* path, size_t* size) {
    FILE* f = fopen(path, "rb");
    unsigned char* data;
    long n;
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    fseek(f, 0, SEEK_SET);
    data = (unsigned char*)malloc(n > 0 ? (size_t)n : 1);
    *size = data && fread(data, 1, (size_t)n, f) == (size_t)n ? (size_t)n : 0;
    fclose(f);
    return data;
}

static int maxDifference(const unsigned char* a, const unsigned char* b, size_t n) {
    int worst = 0;
    size_t i;
    for (i = 0; i < n; ++i) {
        const int d = a[i] > b[i] ? a[i] - b[i] : b[i] - a[i];
        if (d > worst) worst = d;
    }
    return worst;
}

static int checkPack(const char* dir, const char* file, int version, const char* expectedFile, int view,
                     float az, float el, int mode) {
    char path[4096];
    size_t packSize = 0, expectedSize = 0, values;
    unsigned char *pack, *expected, *image;
    float* scores;
    eigenpack_player* player = NULL;
    eigenpack_pack_info info;
    eigenpack_blend used;
    int ok = 1, dView, dBlend;

    snprintf(path, sizeof path, "%s/%s", dir, file);
    pack = readFile(path, &packSize);
    snprintf(path, sizeof path, "%s/%s", dir, expectedFile);
    expected = readFile(path, &expectedSize);
    if (!pack || !expected || packSize == 0) {
        printf("%s: cannot read the pack or %s\n", file, expectedFile);
        return 0;
    }
    if (eigenpack_player_open_memory(pack, packSize, file, NULL, &player) != EIGENPACK_OK) {
        printf("%s\n", eigenpack_player_last_error());
        return 0;
    }
    free(pack); /* the handle keeps what it needs */
    eigenpack_player_get_info(player, &info);
    values = (size_t)info.width * (size_t)info.height * 4;
    if (info.format_version != version || expectedSize != 2 * values) {
        printf("%s: format v%d (expected v%d), %lu expected bytes for %lu\n", file, info.format_version,
               version, (unsigned long)expectedSize, (unsigned long)(2 * values));
        return 0;
    }
    scores = (float*)malloc((size_t)info.scores_per_view * sizeof(float));
    image = (unsigned char*)malloc(values);
    if (eigenpack_player_decode_scores(player, view, scores, (size_t)info.scores_per_view) != EIGENPACK_OK ||
        eigenpack_player_reconstruct_rgba8(player, scores, (size_t)info.scores_per_view, image, values) !=
            EIGENPACK_OK) {
        printf("%s\n", eigenpack_player_last_error());
        return 0;
    }
    dView = maxDifference(image, expected, values);
    if (eigenpack_player_blend_scores(player, az, el, (eigenpack_blend_mode)mode, scores,
                                      (size_t)info.scores_per_view, &used) != EIGENPACK_OK ||
        eigenpack_player_reconstruct_rgba8(player, scores, (size_t)info.scores_per_view, image, values) !=
            EIGENPACK_OK) {
        printf("%s\n", eigenpack_player_last_error());
        return 0;
    }
    dBlend = maxDifference(image, expected + values, values);
    ok = dView <= 2 && dBlend <= 2;
    printf("%s: v%d %dx%d, %d views, %lu bytes on disk, %lu CPU bytes, %lu bytes/frame; view %d max diff %d, "
           "(%g, %g) from %d views max diff %d: %s\n",
           file, info.format_version, info.width, info.height, info.view_count,
           (unsigned long)info.file_bytes, (unsigned long)info.cpu_bytes, (unsigned long)info.bytes_per_frame,
           view, dView, az, el, used.count, dBlend, ok ? "ok" : "MISMATCH");
    free(scores);
    free(image);
    free(expected);
    eigenpack_player_close(player);
    return ok;
}

int main(int argc, char** argv) {
    char path[4096], line[4096], file[256], expected[256];
    FILE* manifest;
    int packs = 0, failures = 0;
    if (argc != 2) {
        fprintf(stderr, "usage: golden_check DATA_DIR\n");
        return 2;
    }
    printf("eigenpack_player %s\n", eigenpack_player_version_string());
    snprintf(path, sizeof path, "%s/golden-packs.txt", argv[1]);
    manifest = fopen(path, "r");
    if (!manifest) {
        printf("%s: cannot open\n", path);
        return 1;
    }
    while (fgets(line, sizeof line, manifest)) {
        int version, view, mode;
        float az, el;
        if (line[0] == '#' || line[0] == '\n') continue;
        if (sscanf(line, "%255s %d %255s %d %f %f %d", file, &version, expected, &view, &az, &el, &mode) !=
            7) {
            printf("%s: malformed line: %s", path, line);
            ++failures;
            continue;
        }
        ++packs;
        if (!checkPack(argv[1], file, version, expected, view, az, el, mode)) ++failures;
    }
    fclose(manifest);
    if (packs == 0) printf("%s: no packs listed\n", path);
    return packs > 0 && failures == 0 ? 0 : 1;
}
