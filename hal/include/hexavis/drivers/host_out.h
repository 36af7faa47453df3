/**
 * @file host_out.h
 * @brief Output files on the host that never leave their name truncated or
 *        half-written: each is written under a temporary name beside its
 *        final one, every write is checked, and the temporary is renamed
 *        over the name only when it is complete (removed otherwise).
 *
 * The temporary is `DIR/.NAME.part-XXXXXX` then an optional suffix (a
 * writer that picks the format from the extension wants ".png"), in the
 * directory of NAME with a link NAME followed, so that the rename replaces
 * the file the link names and is atomic; the directory is synced after the
 * rename, so that the new name survives a crash.  A new file gets 0666 less
 * the umask, as from fopen().  A file replaced is a new file (inode): other
 * hard links to the old one keep the old content, and extended attributes
 * and ACLs are not carried over.  It gets the old file's owner and group
 * and all its mode bits (setuid, setgid, sticky too) when the writer may
 * give it them (root, or the old file's owner when in its group);
 * otherwise it is the writer's, with the old permission bits (0777) only.
 * A NAME that exists and is not a regular file (/dev/null, /dev/full, a
 * FIFO) is written directly: there is nothing to rename.  So is one that
 * leads to an open descriptor (/dev/stdout, /dev/fd/N, /proc/self/fd/N):
 * the pipe or file it has open is never replaced; one of this process's is
 * written through a copy of the descriptor, at the offset it shares with
 * the program's own writes there, as a shell redirection means ("> log"
 * and ">> log" alike), another process's is appended to.
 *
 * Use: hx_host_out_open(), then write to o->f (or let a writer that takes a
 * file name write o->file, leaving o->f unused), then hx_host_out_commit()
 * or hx_host_out_discard().  A writer that itself replaces the file it is
 * given by a rename must not be given a direct one: it would put a file in
 * place of the device.  A set of files that belong together is
 * committed with hx_host_out_commit_set(), which closes every member before
 * it renames any.  The failed calls write "NAME: reason" into msg, NAME as
 * the caller gave it: the program adds its own name or option before it.
 *
 * The mode of a new file comes from umask(), which is read by setting it:
 * open files before starting threads that create files.
 */
#ifndef HEXAVIS_DRIVERS_HOST_OUT_H
#define HEXAVIS_DRIVERS_HOST_OUT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Longest path held, with its NUL (Linux's PATH_MAX). */
#define HX_HOST_OUT_PATH_MAX 4096

/**
 * @brief One output file.  Zero it, or hx_host_out_open() it, before any
 *        other call: a zeroed one is "not opened", and the finishing calls
 *        do nothing for it (a set may hold members that are not wanted).
 */
typedef struct hx_host_out {
    char name[HX_HOST_OUT_PATH_MAX]; /**< the name as given, for messages */
    char path[HX_HOST_OUT_PATH_MAX]; /**< the final name, links and directory resolved */
    char file[HX_HOST_OUT_PATH_MAX]; /**< what is written: the temporary, or when direct
                                          the name made absolute (a link in it kept, so
                                          its extension stays); "" when nothing is
                                          pending */
    FILE *f;     /**< the stream on file; NULL once closed or when not opened */
    int err;     /**< errno of the first failed write, flush, sync or close; 0 */
    bool direct; /**< path exists and is not a regular file: written in place */
} hx_host_out;

/**
 * @brief Where a file named name would go, checked without creating it.
 * @param name      the file name as given
 * @param path      receives name with its directory (and name itself, when it
 *                  is a link) resolved
 * @param path_size size of path
 * @param direct    receives true when name exists and is not a regular file,
 *                  or leads to an open descriptor (its path is then name made
 *                  absolute)
 * @param msg       receives "NAME: reason" on failure
 * @retval 0        *path and *direct written
 * @retval -EINVAL  the name is empty
 * @retval -EISDIR  name is a directory, or names one ("dir/", "..")
 * @retval -ENAMETOOLONG the resolved name does not fit path
 * @retval other    the negative errno of resolving the directory or the link
 *                  (-ENOENT: no such directory, a link to nothing, or a
 *                  descriptor that is not open), or of
 *                  the access check of an existing name that cannot be
 *                  written (-EACCES)
 */
int hx_host_out_resolve(const char *name, char *path, size_t path_size, bool *direct, char *msg,
                        size_t msg_size);

/**
 * @brief Resolve name and create its temporary (or open name itself, when
 *        direct), with the stream o->f on it.  The stream's buffer may be
 *        set with setvbuf() before the first write.
 * @param o      the file; fully overwritten
 * @param name   the final name
 * @param suffix ends the temporary's name; NULL or "" for none
 * @retval 0     o is open
 * @retval <0    as hx_host_out_resolve(), or the negative errno of creating
 *               or opening the file ("cannot create a file in DIR"); o is
 *               then as if zeroed and msg says why
 */
int hx_host_out_open(hx_host_out *o, const char *name, const char *suffix, char *msg,
                     size_t msg_size);

/**
 * @brief fprintf to o->f, keeping the first failure in o->err; once a write
 *        has failed the later ones are skipped.
 * @retval 0   written (to the stream's buffer)
 * @retval <0  -o->err; also when o is not open (-EBADF)
 */
#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
int hx_host_out_printf(hx_host_out *o, const char *fmt, ...);

/**
 * @brief Push what is buffered to the file (a device that takes no write,
 *        /dev/full, is found here rather than at the end).
 * @retval 0   flushed, or o is not open
 * @retval <0  -o->err
 */
int hx_host_out_flush(hx_host_out *o);

/** @brief "NAME: write failed: REASON" of o->err, into msg. */
void hx_host_out_error(const hx_host_out *o, char *msg, size_t msg_size);

/**
 * @brief Flush, fsync (not when direct) and close the stream, every step
 *        checked.  The file stays pending: commit or discard it next.  A
 *        caller that wants to keep what a failed write left may also leave
 *        it (o->file names it).
 * @retval 0   every byte reached the file; also when o is already closed
 *             and no write had failed
 * @retval <0  -o->err, with "NAME: write failed: REASON" in msg
 */
int hx_host_out_close(hx_host_out *o, char *msg, size_t msg_size);

/**
 * @brief Close o (hx_host_out_close()) if still open, rename the
 *        temporary over the final name, and fsync the directory so that the
 *        rename is durable.  When the write or the rename fails nothing is
 *        renamed and the temporary is left: hx_host_out_discard() removes it.
 * @retval 0   o->path holds what was written, durably (nothing to do for a
 *             direct or a not-opened o); nothing is pending any more
 * @retval <0  a write failed (as hx_host_out_close()) or the negative errno
 *             of the rename ("NAME: cannot rename FILE to it: REASON"), as
 *             above; or the negative errno of opening, syncing or closing
 *             the directory after the rename ("NAME: written and in place,
 *             but its directory could not be synced, ..."): then o->path
 *             does hold what was written, though a crash may still bring
 *             the old file back, and nothing is pending (as after success)
 */
int hx_host_out_commit(hx_host_out *o, char *msg, size_t msg_size);

/** @brief Close o, ignoring any error, and remove its temporary; the final
 *         name is as it was.  Nothing for a committed or not-opened o. */
void hx_host_out_discard(hx_host_out *o);

/**
 * @brief Commit a set of n files that belong together: every member is
 *        closed first, and only when all of them are complete are they
 *        renamed, in order.  Members not opened are skipped.
 * @retval 0   every member committed
 * @retval <0  a write failed (nothing renamed; msg ends "no file of the set
 *             was replaced"), or a member's commit failed: then the
 *             members before it are already in place, which msg says ("the
 *             K files before it in the set of M were already replaced"), and
 *             so is that member when only its directory sync failed.
 *             The members not committed are pending:
 *             hx_host_out_discard_set() removes them.
 */
int hx_host_out_commit_set(hx_host_out *set, int n, char *msg, size_t msg_size);

/** @brief hx_host_out_discard() on each of the n members. */
void hx_host_out_discard_set(hx_host_out *set, int n);

/**
 * @brief Whether name can be written as hx_host_out_open() would: a
 *        temporary is created beside it (resolved as by
 *        hx_host_out_resolve()) and removed, or, when name is direct (a
 *        device, a FIFO), only its write access is checked and nothing is
 *        created.  For an output that another writer creates later (a video).
 * @retval 0   it can
 * @retval <0  as hx_host_out_open(), with msg
 */
int hx_host_out_probe(const char *name, char *msg, size_t msg_size);

/**
 * @brief Whether all a program wrote to standard output reached it: stdout
 *        is flushed, and with final also closed, so that a failure that
 *        shows only then (a full disk, /dev/full) is seen.
 * @retval 0   everything written
 * @retval <0  the negative errno of the failure: stdio's, else that of an
 *             empty write to the descriptor, else -EIO
 */
int hx_host_stdout_status(bool final);

/**
 * @brief hx_host_stdout_status(), telling a failure on standard error as
 *        "PROG: standard output: cannot write WHAT: REASON".
 * @param prog  the program's name (with its command, if it has commands)
 * @param what  what was written ("the help", "the results")
 * @param final as hx_host_stdout_status()
 * @retval 0   everything written
 * @retval <0  as hx_host_stdout_status(), the message written
 */
int hx_host_stdout_report(const char *prog, const char *what, bool final);

#ifdef __cplusplus
}
#endif
#endif
