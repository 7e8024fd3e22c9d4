/* SPDX-License-Identifier: BSD-3-Clause */
/* outfile.h: the output files of mwidth-rtd (--log, --json). The daemon may
 * run as root and write into directories other users own, so a file is
 * never opened through a symbolic link and never truncated in place:
 *   - "-" is stdout;
 *   - a path that does not exist is created with O_CREAT | O_EXCL (which
 *     never follows a link, even a dangling one, and fails if anything
 *     appears there between the check and the open);
 *   - an existing regular file is refused unless overwrite is set; then the
 *     output goes to a new temporary file in the same directory (O_EXCL) and
 *     mw_outfile_publish() renames it over the name. A rename replaces the
 *     directory entry, never the inode behind it: a symlink or a hard link
 *     planted under the name is replaced, its target is left alone;
 *   - a symbolic link, a FIFO, a device or a directory is refused;
 *   - the file is held with flock(LOCK_EX) (the old one too, until the rename),
 *     so that a second instance on the same path refuses.
 * The directory is opened once and every later step names the file relative
 * to it (openat, renameat, unlinkat), so that swapping the directory after
 * the check changes nothing. Symbolic links in the directory part of the path
 * are the caller's path and are followed; the last component never is.
 * POSIX.1-2008 only. */
#ifndef MW_RT_OUTFILE_H
#define MW_RT_OUTFILE_H

#include <stddef.h>

#define MW_OUTFILE_PATH 1024

typedef struct mw_outfile {
    int  fd;               /* where to write: -1 none, 1 for "-" */
    int  dirfd;            /* the file's directory, -1 for "-" */
    int  oldfd;            /* the existing file, locked until the rename, or -1 */
    int  replace;          /* 1: fd is a temporary file, renamed over base by publish */
    int  published;        /* the output is under its name */
    unsigned long long dev, ino;   /* the file fd has open (st_dev, st_ino) */
    char path[MW_OUTFILE_PATH];   /* as given, for messages */
    char base[256];        /* last component */
    char tmp[256];         /* the temporary file's name in dirfd, when replace */
} mw_outfile;

/* No file: fd, dirfd and oldfd -1 (what mw_outfile_close expects). */
void mw_outfile_init(mw_outfile *o);
/* The checks of mw_outfile_open without creating or changing anything (the
 * dry run, and the refusals before any device is opened). what names the
 * option in messages ("log", "--json"). MW_OK, or an error code with a
 * one-line reason in msg. */
int mw_outfile_check(const char *what, const char *path, int overwrite, char *msg, size_t len);
/* Opens the output for writing (see above). o->fd is then valid. MW_OK, or an
 * error code with a one-line reason in msg (o is then closed). */
int mw_outfile_open(mw_outfile *o, const char *what, const char *path, int overwrite, char *msg, size_t len);
/* Puts a replacement under its name (renameat) and releases the old file;
 * nothing to do for a new file or stdout. MW_OK or MW_EIO with msg. */
int mw_outfile_publish(mw_outfile *o, char *msg, size_t len);
/* Closes fd (unless it is stdout or already closed: pass fd_closed = 1 after
 * an fclose of an fdopen'ed stream). With discard = 1, what this run created
 * is removed (a refused run, a failed JSON): the temporary file, or a new
 * file, only if the name still points to the file opened. */
void mw_outfile_close(mw_outfile *o, int fd_closed, int discard);
/* 1 if a and b name the same output: both "-", the same string, the same
 * existing file (st_dev, st_ino), or the same name in the same directory. */
int mw_outfile_same(const char *a, const char *b);

#endif
