/*
 * The ground-truth shared-memory object (truth.h).
 *
 * Sequence lock with GCC __atomic builtins.  Writer: seq odd (relaxed
 * store), release fence, sample stores, then seq even with a release
 * store, so a reader that sees the even value with an acquire load also
 * sees the whole sample.  Reader: acquire load of seq, copy, acquire fence,
 * relaxed reload of seq; equal and even means the copy is consistent.  The
 * sample is copied word by word with relaxed atomics rather than memcpy,
 * so the racy copy a retry throws away is not a data race in the C model.
 */
#include "truth.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

/* Attempts before hx_truth_read() gives up with -EAGAIN; a writer is inside
 * an update for well under a microsecond, so this only bounds a writer that
 * died mid-update. */
#define TRUTH_READ_ATTEMPTS 1000

_Static_assert(sizeof(hx_truth_sample) % sizeof(uint32_t) == 0,
               "the sample is copied in 32-bit words");

static void copy_words(uint32_t *dst, const uint32_t *src, size_t n)
{
    for (size_t i = 0; i < n; i++)
        __atomic_store_n(&dst[i], __atomic_load_n(&src[i], __ATOMIC_RELAXED), __ATOMIC_RELAXED);
}

int hx_truth_writer_open(hx_truth_writer *w, const char *name)
{
    if (w == NULL)
        return -EINVAL;
    w->shm = NULL;
    if (name == NULL)
        name = HX_TRUTH_DEFAULT_NAME;
    if (name[0] != '/' || strlen(name) >= sizeof w->name)
        return -EINVAL;
    int fd = shm_open(name, O_RDWR | O_CREAT, 0644);
    if (fd < 0)
        return -errno;
    void *p = MAP_FAILED;
    if (ftruncate(fd, (off_t)sizeof(hx_truth_shm)) == 0)
        p = mmap(NULL, sizeof(hx_truth_shm), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    int e = errno; /* of the call that failed, when one did */
    close(fd);
    if (p == MAP_FAILED) {
        /* the name is this writer's (it takes over a dead one's too): an
         * object it cannot use must not stay behind in /dev/shm */
        shm_unlink(name);
        return -e;
    }
    hx_truth_shm *shm = p;
    /* Taking over an object a dead writer left: invalidate the magic first
     * so a reader never pairs the new header with a stale sample, and start
     * the sequence at 0 ("no sample yet"). */
    __atomic_store_n(&shm->magic, 0u, __ATOMIC_RELAXED);
    __atomic_store_n(&shm->seq, 0u, __ATOMIC_RELAXED);
    __atomic_thread_fence(__ATOMIC_RELEASE);
    memset(&shm->sample, 0, sizeof shm->sample);
    shm->version = HX_TRUTH_VERSION;
    shm->reserved = 0;
    __atomic_store_n(&shm->magic, HX_TRUTH_MAGIC, __ATOMIC_RELEASE);
    w->shm = shm;
    snprintf(w->name, sizeof w->name, "%s", name);
    return 0;
}

void hx_truth_publish(hx_truth_writer *w, const hx_truth_sample *s)
{
    if (w == NULL || w->shm == NULL || s == NULL)
        return;
    hx_truth_shm *shm = w->shm;
    uint32_t seq = __atomic_load_n(&shm->seq, __ATOMIC_RELAXED);
    /* seq 0 means "no sample yet", so the first sample makes it 2, and a
     * wrap skips 0. */
    uint32_t odd = seq + 1u;
    __atomic_store_n(&shm->seq, odd, __ATOMIC_RELAXED);
    __atomic_thread_fence(__ATOMIC_RELEASE);
    copy_words((uint32_t *)(void *)&shm->sample, (const uint32_t *)(const void *)s,
               sizeof *s / sizeof(uint32_t));
    uint32_t even = odd + 1u;
    if (even == 0u)
        even = 2u;
    __atomic_store_n(&shm->seq, even, __ATOMIC_RELEASE);
}

void hx_truth_writer_close(hx_truth_writer *w)
{
    if (w == NULL || w->shm == NULL)
        return;
    munmap(w->shm, sizeof(hx_truth_shm));
    w->shm = NULL;
    shm_unlink(w->name);
}

int hx_truth_reader_open(hx_truth_reader *r, const char *name)
{
    if (r == NULL)
        return -EINVAL;
    r->shm = NULL;
    if (name == NULL)
        name = HX_TRUTH_DEFAULT_NAME;
    int fd = shm_open(name, O_RDONLY, 0);
    if (fd < 0)
        return -errno;
    struct stat st;
    if (fstat(fd, &st) != 0) {
        int e = errno;
        close(fd);
        return -e;
    }
    if ((size_t)st.st_size != sizeof(hx_truth_shm)) {
        close(fd);
        return -EPROTO;
    }
    void *p = mmap(NULL, sizeof(hx_truth_shm), PROT_READ, MAP_SHARED, fd, 0);
    int e = errno;
    close(fd);
    if (p == MAP_FAILED)
        return -e;
    const hx_truth_shm *shm = p;
    if (__atomic_load_n(&shm->magic, __ATOMIC_ACQUIRE) != HX_TRUTH_MAGIC ||
        shm->version != HX_TRUTH_VERSION) {
        munmap(p, sizeof(hx_truth_shm));
        return -EPROTO;
    }
    r->shm = shm;
    return 0;
}

int hx_truth_read(const hx_truth_reader *r, hx_truth_sample *out)
{
    if (r == NULL || r->shm == NULL || out == NULL)
        return -EINVAL;
    const hx_truth_shm *shm = r->shm;
    for (int i = 0; i < TRUTH_READ_ATTEMPTS; i++) {
        uint32_t s1 = __atomic_load_n(&shm->seq, __ATOMIC_ACQUIRE);
        if (s1 == 0u)
            return -ENODATA;
        if (s1 & 1u)
            continue;
        copy_words((uint32_t *)(void *)out, (const uint32_t *)(const void *)&shm->sample,
                   sizeof *out / sizeof(uint32_t));
        __atomic_thread_fence(__ATOMIC_ACQUIRE);
        if (__atomic_load_n(&shm->seq, __ATOMIC_RELAXED) == s1)
            return 0;
    }
    return -EAGAIN;
}

void hx_truth_reader_close(hx_truth_reader *r)
{
    if (r == NULL || r->shm == NULL)
        return;
    munmap((void *)(uintptr_t)r->shm, sizeof(hx_truth_shm));
    r->shm = NULL;
}
