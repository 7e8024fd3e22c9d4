/* SPDX-License-Identifier: BSD-3-Clause */
/* outfile.c: output files that never follow a link (outfile.h). */
#include "outfile.h"
#include "mwidth/errors.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

/* the directory and last component of path; -1 when path names a directory */
static int split(const char *path, char *dir, size_t dlen, char *base, size_t blen)
{
    const char *slash = strrchr(path, '/');
    size_t n;
    if (!slash) {
        snprintf(dir, dlen, ".");
        snprintf(base, blen, "%s", path);
    } else {
        n = (size_t)(slash - path);
        if (n == 0)
            n = 1;              /* "/name": the root */
        if (n >= dlen)
            n = dlen - 1;
        memcpy(dir, path, n);
        dir[n] = '\0';
        snprintf(base, blen, "%s", slash + 1);
    }
    return base[0] && strcmp(base, ".") && strcmp(base, "..") ? 0 : -1;
}

static int fail(char *msg, size_t len, const char *what, const char *path, int code, const char *why)
{
    snprintf(msg, len, "%s %s: %s", what, path, why);
    return code;
}

static int open_dir(const char *what, const char *path, char *base, size_t blen, int *dirfd,
                    char *msg, size_t len)
{
    char dir[MW_OUTFILE_PATH];
    if (strlen(path) >= MW_OUTFILE_PATH)
        return fail(msg, len, what, path, MW_EINVAL, "path too long");
    if (split(path, dir, sizeof dir, base, blen))
        return fail(msg, len, what, path, MW_EINVAL, "not a regular file (Is a directory)");
    if (strlen(path) - strlen(dir) > blen)
        return fail(msg, len, what, path, MW_EINVAL, strerror(ENAMETOOLONG));
    *dirfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (*dirfd < 0)
        return fail(msg, len, what, path, MW_EIO, strerror(errno));
    return MW_OK;
}

/* what is under base in dirfd now: 0 (nothing), 1 (a regular file, its
 * status in st), or an error code with msg (a link, not a regular file) */
static int existing(int dirfd, const char *what, const char *path, const char *base, struct stat *st,
                    char *msg, size_t len)
{
    if (fstatat(dirfd, base, st, AT_SYMLINK_NOFOLLOW) != 0) {
        if (errno == ENOENT)
            return 0;
        return fail(msg, len, what, path, MW_EIO, strerror(errno));
    }
    if (S_ISLNK(st->st_mode))
        return fail(msg, len, what, path, MW_EPERM, "is a symbolic link (never followed: name the file itself)");
    if (!S_ISREG(st->st_mode))
        return fail(msg, len, what, path, MW_EINVAL, "not a regular file (use a file path, or - for stdout)");
    return 1;
}

/* the existing regular file, opened without following a link and locked
 * (shared for a check, exclusive to replace it): its fd, or -1 with msg */
static int lock_existing(int dirfd, const char *what, const char *path, const char *base,
                         const struct stat *st, int exclusive, int *rc, char *msg, size_t len)
{
    struct stat now;
    int f = openat(dirfd, base, O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
    if (f < 0) {
        *rc = fail(msg, len, what, path, errno == ELOOP ? MW_EPERM : MW_EIO,
                   errno == ELOOP ? "is a symbolic link (never followed: name the file itself)" : strerror(errno));
        return -1;
    }
    if (fstat(f, &now) != 0 || !S_ISREG(now.st_mode) || now.st_dev != st->st_dev || now.st_ino != st->st_ino) {
        close(f);
        *rc = fail(msg, len, what, path, MW_EPERM, "changed while it was checked (refused)");
        return -1;
    }
    if (flock(f, (exclusive ? LOCK_EX : LOCK_SH) | LOCK_NB) != 0) {
        int e = errno;
        close(f);
        *rc = fail(msg, len, what, path, MW_EPERM,
                   e == EWOULDBLOCK ? "in use by another mwidth-rtd (locked)" : strerror(e));
        return -1;
    }
    return f;
}

static const char exists_msg[] = "exists (refused: --overwrite replaces it)";

int mw_outfile_check(const char *what, const char *path, int overwrite, char *msg, size_t len)
{
    struct stat st;
    char base[256];
    int dirfd, rc, f;
    if (strcmp(path, "-") == 0)
        return MW_OK;
    if ((rc = open_dir(what, path, base, sizeof base, &dirfd, msg, len)) != MW_OK)
        return rc;
    rc = existing(dirfd, what, path, base, &st, msg, len);
    if (rc == 1) {
        f = lock_existing(dirfd, what, path, base, &st, 0, &rc, msg, len);
        if (f >= 0) {
            close(f);
            rc = overwrite ? 0 : fail(msg, len, what, path, MW_EPERM, exists_msg);
        }
    }
    if (rc == 0 && faccessat(dirfd, ".", W_OK, 0) != 0)
        rc = fail(msg, len, what, path, MW_EIO, strerror(errno));
    close(dirfd);
    return rc;
}

void mw_outfile_init(mw_outfile *o)
{
    memset(o, 0, sizeof *o);
    o->fd = o->dirfd = o->oldfd = -1;
}

int mw_outfile_open(mw_outfile *o, const char *what, const char *path, int overwrite, char *msg, size_t len)
{
    const int flags = O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC | O_NOCTTY;
    struct stat st;
    int rc, i;
    mw_outfile_init(o);
    snprintf(o->path, sizeof o->path, "%s", path);
    if (strcmp(path, "-") == 0) {
        o->fd = STDOUT_FILENO;
        o->published = 1;
        return MW_OK;
    }
    if ((rc = open_dir(what, path, o->base, sizeof o->base, &o->dirfd, msg, len)) != MW_OK)
        return rc;
    rc = existing(o->dirfd, what, path, o->base, &st, msg, len);
    if (rc == 1) {
        if (!overwrite) {
            int f = lock_existing(o->dirfd, what, path, o->base, &st, 0, &rc, msg, len);
            if (f >= 0) {     /* not in use by another instance: it merely exists */
                close(f);
                rc = fail(msg, len, what, path, MW_EPERM, exists_msg);
            }
            mw_outfile_close(o, 0, 0);
            return rc;
        }
        o->oldfd = lock_existing(o->dirfd, what, path, o->base, &st, 1, &rc, msg, len);
        if (o->oldfd < 0) {
            mw_outfile_close(o, 0, 0);
            return rc;
        }
        /* a fresh name next to it: O_EXCL, a few tries against a name taken meanwhile */
        o->replace = 1;
        for (i = 0; i < 16 && o->fd < 0; i++) {
            snprintf(o->tmp, sizeof o->tmp, ".%.200s.%ld.%d.tmp", o->base, (long)getpid(), i);
            o->fd = openat(o->dirfd, o->tmp, flags, 0644);
            if (o->fd < 0 && errno != EEXIST)
                break;
        }
    } else if (rc == 0) {
        o->fd = openat(o->dirfd, o->base, flags, 0644);
        o->published = 1;
    } else {
        mw_outfile_close(o, 0, 0);
        return rc;
    }
    if (o->fd < 0) {
        int e = errno;
        o->tmp[0] = '\0';
        mw_outfile_close(o, 0, 0);
        /* EEXIST: something appeared under the name after the check; ELOOP: a link */
        return fail(msg, len, what, path, e == EEXIST || e == ELOOP ? MW_EPERM : MW_EIO,
                    e == EEXIST ? "appeared while it was opened (refused)" : strerror(e));
    }
    if (fstat(o->fd, &st) == 0) {
        o->dev = (unsigned long long)st.st_dev;
        o->ino = (unsigned long long)st.st_ino;
    }
    if (!o->ino || flock(o->fd, LOCK_EX | LOCK_NB) != 0) {
        int e = errno;
        mw_outfile_close(o, 0, 1);
        return fail(msg, len, what, path, MW_EPERM, strerror(e));
    }
    return MW_OK;
}

int mw_outfile_publish(mw_outfile *o, char *msg, size_t len)
{
    if (o->published || !o->replace)
        return MW_OK;
    if (renameat(o->dirfd, o->tmp, o->dirfd, o->base) != 0) {
        snprintf(msg, len, "%s: cannot replace it with %s: %s", o->path, o->tmp, strerror(errno));
        return MW_EIO;
    }
    o->published = 1;
    o->tmp[0] = '\0';
    if (o->oldfd >= 0)
        close(o->oldfd);      /* the old file, unlinked by the rename: its lock goes with it */
    o->oldfd = -1;
    return MW_OK;
}

/* removes name from dirfd if it still is the file opened */
static void unlink_if_ours(const mw_outfile *o, const char *name)
{
    struct stat st;
    if (fstatat(o->dirfd, name, &st, AT_SYMLINK_NOFOLLOW) == 0 && S_ISREG(st.st_mode) &&
        (unsigned long long)st.st_dev == o->dev && (unsigned long long)st.st_ino == o->ino)
        unlinkat(o->dirfd, name, 0);
}

void mw_outfile_close(mw_outfile *o, int fd_closed, int discard)
{
    int opened = o->ino != 0 || o->dev != 0;
    if (o->dirfd >= 0 && opened) {
        if (o->replace && !o->published && o->tmp[0])
            unlink_if_ours(o, o->tmp);    /* an unpublished replacement is never kept: the old file stays */
        else if (discard && !o->replace)
            unlink_if_ours(o, o->base);
    }
    if (!fd_closed && o->fd > STDOUT_FILENO)
        close(o->fd);
    if (o->oldfd >= 0)
        close(o->oldfd);
    if (o->dirfd >= 0)
        close(o->dirfd);
    o->fd = o->dirfd = o->oldfd = -1;
    o->dev = o->ino = 0;
}

int mw_outfile_same(const char *a, const char *b)
{
    char da[MW_OUTFILE_PATH], db[MW_OUTFILE_PATH], ba[256], bb[256];
    struct stat sa, sb;
    if (strcmp(a, b) == 0)
        return 1;
    if (strcmp(a, "-") == 0 || strcmp(b, "-") == 0)
        return 0;
    if (lstat(a, &sa) == 0 && lstat(b, &sb) == 0)
        return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
    /* not both there yet: the same last component in the same directory */
    if (split(a, da, sizeof da, ba, sizeof ba) || split(b, db, sizeof db, bb, sizeof bb) || strcmp(ba, bb))
        return 0;
    return stat(da, &sa) == 0 && stat(db, &sb) == 0 && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}
