/* Raw WebSocket connections over TCP: what a misbehaving peer does that
 * the client library never would (resets mid-frame, tiny receive buffers). */
#define _DEFAULT_SOURCE
#include "soak.h"

/* ---- raw WebSocket over TCP ---------------------------------------------- */

/* Sends (send != 0) or receives exactly n bytes; -1 on an error or EOF. */
static int xfer_all(int fd, void *p, size_t n, int send_)
{
    unsigned char *b = p;
    while (n) {
        ssize_t k = send_ ? send(fd, b, n, MSG_NOSIGNAL) : recv(fd, b, n, 0);
        if (k < 0 && errno == EINTR)
            continue;
        if (k <= 0)
            return -1;
        b += k;
        n -= (size_t)k;
    }
    return 0;
}

static int write_all(int fd, const void *p, size_t n)
{
    return xfer_all(fd, (void *)p, n, 1);
}

static int read_exact(int fd, void *p, size_t n)
{
    return xfer_all(fd, p, n, 0);
}

/* A WebSocket upgrade on a new socket (rcvbuf: SO_RCVBUF before connect,
 * 0 for the default); -1 if it cannot connect. */
int raw_open(int rcvbuf)
{
    struct sockaddr_in a;
    struct timeval tv = {2, 0};
    char req[512];
    int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0)
        return -1;
    if (rcvbuf)
        setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
    tv.tv_sec = g_reply_ms / 1000;
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons((uint16_t)g_port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    snprintf(req, sizeof req,
             "GET /ws?token=%s HTTP/1.1\r\nHost: %s:%d\r\nUpgrade: websocket\r\n"
             "Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
             "Sec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: shearcast.v1\r\n\r\n",
             g_token, g_host, g_port);
    if (connect(fd, (struct sockaddr *)&a, sizeof a) || write_all(fd, req, strlen(req))) {
        close(fd);
        return -1;
    }
    return fd;
}

/* Reads the upgrade's answer (up to the blank line): 0 for 101. */
int raw_wait_101(int fd)
{
    char buf[2048];
    size_t n = 0;
    while (n + 1 < sizeof buf) {
        if (read_exact(fd, buf + n, 1))
            return -1;
        n++;
        if (n >= 4 && !memcmp(buf + n - 4, "\r\n\r\n", 4))
            break;
    }
    buf[n] = '\0';
    return strncmp(buf, "HTTP/1.1 101", 12) ? -1 : 0;
}

/* A masked frame whose header announces len bytes, of which only the
 * first `upto` are sent. */
int ws_send(int fd, int opcode, const void *data, size_t len, size_t upto,
                   uint64_t *rng)
{
    unsigned char h[14], *p;
    size_t hn = 0;
    uint32_t key = (uint32_t)rnd(rng);
    int rc;
    h[hn++] = (unsigned char)(0x80 | opcode);
    if (len < 126) {
        h[hn++] = (unsigned char)(0x80 | len);
    } else if (len < 65536) {
        h[hn++] = 0x80 | 126;
        h[hn++] = (unsigned char)(len >> 8);
        h[hn++] = (unsigned char)len;
    } else {
        h[hn++] = 0x80 | 127;
        for (int i = 7; i >= 0; i--)
            h[hn++] = (unsigned char)((uint64_t)len >> (8 * i));
    }
    memcpy(h + hn, &key, 4);
    hn += 4;
    if (upto > len)
        upto = len;
    if (!(p = malloc(upto ? upto : 1)))
        return -1;
    for (size_t i = 0; i < upto; i++)
        p[i] = ((const unsigned char *)data)[i] ^ ((const unsigned char *)&key)[i % 4];
    rc = write_all(fd, h, hn) || write_all(fd, p, upto) ? -1 : 0;
    free(p);
    return rc;
}

int ws_text(int fd, const char *t, uint64_t *rng)
{
    return ws_send(fd, 1, t, strlen(t), strlen(t), rng);
}

/* The next server frame's opcode and payload length (unmasked). */
int ws_header(int fd, int *opcode, uint64_t *len)
{
    unsigned char h[8];
    if (read_exact(fd, h, 2))
        return -1;
    *opcode = h[0] & 15;
    *len = h[1] & 127;
    if (*len == 126) {
        if (read_exact(fd, h, 2))
            return -1;
        *len = (uint64_t)h[0] << 8 | h[1];
    } else if (*len == 127) {
        if (read_exact(fd, h, 8))
            return -1;
        *len = 0;
        for (int i = 0; i < 8; i++)
            *len = *len << 8 | h[i];
    }
    return 0;
}

int ws_skip(int fd, uint64_t n)
{
    unsigned char buf[4096];
    while (n) {
        size_t k = n < sizeof buf ? (size_t)n : sizeof buf;
        if (read_exact(fd, buf, k))
            return -1;
        n -= k;
    }
    return 0;
}

/* Closes: with rst, a TCP reset (SO_LINGER 0) instead of a FIN. */
void raw_close(int fd, int rst)
{
    if (rst) {
        struct linger l = {1, 0};
        setsockopt(fd, SOL_SOCKET, SO_LINGER, &l, sizeof l);
    }
    close(fd);
}

