/* See fw_out.h. */
#include "fw_out.h"

#include <string.h>
#include <unistd.h>

static void put(fw_line_t *l, char c)
{
    if (l->len + 1u >= sizeof l->buf) {
        fw_line_flush(l);
    }
    l->buf[l->len++] = c;
}

void fw_line_str(fw_line_t *l, const char *s)
{
    while (*s != '\0') {
        put(l, *s++);
    }
}

void fw_line_u32(fw_line_t *l, uint32_t v)
{
    char tmp[11];
    int n = 0;
    do {
        tmp[n++] = (char)('0' + v % 10u);
        v /= 10u;
    } while (v != 0u);
    while (n > 0) {
        put(l, tmp[--n]);
    }
}

static void hex(fw_line_t *l, uint64_t bits, int digits)
{
    static const char HEX[] = "0123456789abcdef";
    for (int i = digits - 1; i >= 0; --i) {
        put(l, HEX[(bits >> (4 * i)) & 0xFu]);
    }
}

void fw_line_real(fw_line_t *l, ipc_real_t v)
{
    put(l, ' ');
    if (sizeof v == 4u) {
        uint32_t b;
        memcpy(&b, &v, sizeof b);
        hex(l, b, 8);
    } else {
        uint64_t b;
        memcpy(&b, &v, sizeof b);
        hex(l, b, 16);
    }
}

void fw_line_flush(fw_line_t *l)
{
    size_t done = 0;
    while (done < l->len) {
        const ssize_t n = write(1, l->buf + done, l->len - done);
        if (n <= 0) {
            break;
        }
        done += (size_t)n;
    }
    l->len = 0;
}
