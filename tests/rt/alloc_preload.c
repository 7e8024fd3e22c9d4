/* SPDX-License-Identifier: BSD-3-Clause */
/* alloc_preload.c: an LD_PRELOAD allocation counter (build/tests/rt/
 * libmwalloc.so). It interposes malloc, calloc, realloc, free,
 * posix_memalign and aligned_alloc for the whole process, so that it sees the
 * allocations made inside shared libraries (libusb, libc) too, which the
 * link-time --wrap of test_rt_alloc cannot. Only the armed thread is counted,
 * and allocations made while that thread is inside ioctl() are counted apart:
 * under umockdev an ioctl is answered by the emulator through its own preload
 * library, whose allocations are the test bench's, not the daemon's.
 * A test finds the counter with dlsym(RTLD_DEFAULT, "mw_alloc_counter_arm"). */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

typedef void *(*malloc_fn)(size_t);
typedef void *(*calloc_fn)(size_t, size_t);
typedef void *(*realloc_fn)(void *, size_t);
typedef void (*free_fn)(void *);
typedef int (*memalign_fn)(void **, size_t, size_t);
typedef void *(*aligned_fn)(size_t, size_t);
typedef int (*ioctl_fn)(int, unsigned long, ...);

static malloc_fn real_malloc;
static calloc_fn real_calloc;
static realloc_fn real_realloc;
static free_fn real_free;
static memalign_fn real_memalign;
static aligned_fn real_aligned;
static ioctl_fn real_ioctl;

/* dlsym itself may calloc before real_calloc is known: serve it from here */
static char boot[4096];
static size_t boot_used;
static int resolving;

static volatile int armed;
static pthread_t counted;
static volatile int in_ioctl;
static volatile long n_counted, n_emulated;

static void resolve(void)
{
    if (real_malloc || resolving)
        return;
    resolving = 1;
    real_malloc = (malloc_fn)(uintptr_t)dlsym(RTLD_NEXT, "malloc");
    real_calloc = (calloc_fn)(uintptr_t)dlsym(RTLD_NEXT, "calloc");
    real_realloc = (realloc_fn)(uintptr_t)dlsym(RTLD_NEXT, "realloc");
    real_free = (free_fn)(uintptr_t)dlsym(RTLD_NEXT, "free");
    real_memalign = (memalign_fn)(uintptr_t)dlsym(RTLD_NEXT, "posix_memalign");
    real_aligned = (aligned_fn)(uintptr_t)dlsym(RTLD_NEXT, "aligned_alloc");
    real_ioctl = (ioctl_fn)(uintptr_t)dlsym(RTLD_NEXT, "ioctl");
    resolving = 0;
}

static void count(void)
{
    if (armed && pthread_equal(pthread_self(), counted)) {
        if (in_ioctl)
            n_emulated++;
        else
            n_counted++;
    }
}

static int from_boot(const void *p)
{
    return (const char *)p >= boot && (const char *)p < boot + sizeof boot;
}

void mw_alloc_counter_arm(int on)
{
    resolve();
    counted = pthread_self();
    if (on)
        n_counted = n_emulated = 0;
    armed = on;
}

long mw_alloc_counter_count(void) { return n_counted; }
long mw_alloc_counter_emulated(void) { return n_emulated; }

void *malloc(size_t n)
{
    resolve();
    count();
    return real_malloc(n);
}

void *calloc(size_t n, size_t s)
{
    if (!real_calloc) {
        if (resolving) {           /* dlsym's own allocation */
            size_t need = (n * s + 15) & ~(size_t)15;
            void *p;
            if (boot_used + need > sizeof boot)
                return NULL;
            p = boot + boot_used;
            boot_used += need;
            memset(p, 0, need);
            return p;
        }
        resolve();
    }
    count();
    return real_calloc(n, s);
}

void *realloc(void *p, size_t n)
{
    resolve();
    count();
    return real_realloc(p, n);
}

void free(void *p)
{
    if (!p || from_boot(p))
        return;
    resolve();
    count();
    real_free(p);
}

int posix_memalign(void **p, size_t a, size_t n)
{
    resolve();
    count();
    return real_memalign(p, a, n);
}

void *aligned_alloc(size_t a, size_t n)
{
    resolve();
    count();
    return real_aligned(a, n);
}

int ioctl(int fd, unsigned long req, ...)
{
    va_list ap;
    void *arg;
    int rc, mine;
    va_start(ap, req);
    arg = va_arg(ap, void *);
    va_end(ap);
    resolve();
    mine = armed && pthread_equal(pthread_self(), counted);
    if (mine)
        in_ioctl = 1;
    rc = real_ioctl(fd, req, arg);
    if (mine)
        in_ioctl = 0;
    return rc;
}
