/* JSON records of many samples from the numbers' text, in one pass (the native backend of
 * wrench.solve's JSON writer, issue 17).
 *
 * The numbers come formatted by orjson as JSON arrays, "[t0,t1,…]" for the sample times
 * and "[v0,v1,…]" for the n·k values (sample-major); a number never holds a comma.  Every
 * sample's records follow one template: literal text segments lit[off[s]:off[s + 1]]
 * around nslot slots, slot[s] = -1 for the sample's time, else the index of one of its k
 * values.  The output is, for each sample, seg 0, slot 0, seg 1, …, slot nslot−1,
 * seg nslot: the same bytes as the numpy writer with its padding dropped.
 */
#include <stdlib.h>
#include <string.h>

#include "native.h"

/* the start and length of each of the count numbers of the JSON array text[0:len];
 * returns 0, or -3 if the text does not hold exactly count numbers */
static int split_numbers(const char *text, int64_t len, int64_t count, int64_t *start,
                         int64_t *size)
{
    if (len < 2 || text[0] != '[' || text[len - 1] != ']')
        return -3;
    if (count == 0)
        return len == 2 ? 0 : -3;
    int64_t k = 0, s = 1;
    for (int64_t p = 1; p < len - 1; p++) {
        if (text[p] == ',') {
            if (k >= count - 1)
                return -3;
            start[k] = s;
            size[k] = p - s;
            k++;
            s = p + 1;
        }
    }
    if (k != count - 1)
        return -3;
    start[k] = s;
    size[k] = len - 1 - s;
    return 0;
}

int64_t sx_json_records(const char *tt, int64_t tt_len, const char *vt, int64_t vt_len,
                        int64_t n, int64_t k, const char *lit, const int64_t *off,
                        const int64_t *slot, int64_t nslot, char *out, int64_t cap)
{
    int64_t *ts = malloc(sizeof(int64_t) * 2 * (size_t)(n > 0 ? n : 1));
    int64_t *vs = malloc(sizeof(int64_t) * 2 * (size_t)(n * k > 0 ? n * k : 1));
    int64_t w = -1;
    if (ts == NULL || vs == NULL)
        goto done;
    w = split_numbers(tt, tt_len, n, ts, ts + n);
    if (w == 0)
        w = split_numbers(vt, vt_len, n * k, vs, vs + n * k);
    if (w != 0)
        goto done;
    /* w = 0: the bytes written so far */
    for (int64_t i = 0; i < n; i++) {
        for (int64_t s = 0; s <= nslot; s++) {
            const int64_t m = off[s + 1] - off[s];
            const char *src = NULL;
            int64_t len = 0;
            if (s < nslot) {
                if (slot[s] < 0) {
                    src = tt + ts[i];
                    len = ts[n + i];
                } else {
                    const int64_t q = i * k + slot[s];
                    src = vt + vs[q];
                    len = vs[n * k + q];
                }
            }
            if (w + m + len > cap) {
                w = -2;
                goto done;
            }
            memcpy(out + w, lit + off[s], (size_t)m);
            w += m;
            if (len) {
                memcpy(out + w, src, (size_t)len);
                w += len;
            }
        }
    }
done:
    free(ts);
    free(vs);
    return w;
}
