#include "hexavis/drivers/host_out.h"

#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* "NAME: reason" into msg; returns rc. */
#if defined(__GNUC__)
__attribute__((format(printf, 4, 5)))
#endif
static int fail(int rc, char *msg, size_t msg_size, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, msg_size, fmt, ap);
    va_end(ap);
    return rc;
}

/* More of the message after what msg holds. */
#if defined(__GNUC__)
__attribute__((format(printf, 3, 4)))
#endif
static void append(char *msg, size_t msg_size, const char *fmt, ...)
{
    size_t len = msg != NULL ? strlen(msg) : 0;
    if (len + 1 >= msg_size)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg + len, msg_size - len, fmt, ap);
    va_end(ap);
}

/* errno of a failed stdio call that may not set it */
static int stdio_errno(void) { return errno != 0 ? errno : EIO; }

/* name made absolute into out: its directory resolved, name itself not (a
 * link stays a link, and its extension stays). */
static int absolute(const char *name, char *out, size_t out_size, char *msg, size_t msg_size)
{
    const char *slash = strrchr(name, '/');
    const char *base = slash != NULL ? slash + 1 : name;
    if (base[0] == '\0' || strcmp(base, ".") == 0 || strcmp(base, "..") == 0)
        return fail(-EISDIR, msg, msg_size, "%s: names a directory, not a file", name);
    char dir[HX_HOST_OUT_PATH_MAX];
    size_t n = slash == NULL || slash == name ? 1 : (size_t)(slash - name);
    if (n >= sizeof dir)
        return fail(-ENAMETOOLONG, msg, msg_size, "%s: the name is too long", name);
    memcpy(dir, slash == NULL ? "." : name, n);
    dir[n] = '\0';
    char *rdir = realpath(dir, NULL);
    if (rdir == NULL) {
        int e = errno;
        return fail(-e, msg, msg_size, "%s: directory %s: %s", name, dir, strerror(e));
    }
    size_t rl = strlen(rdir);
    int len = snprintf(out, out_size, "%s%s%s", rdir, rdir[rl - 1] == '/' ? "" : "/", base);
    free(rdir);
    if (len < 0 || (size_t)len >= out_size)
        return fail(-ENAMETOOLONG, msg, msg_size, "%s: the name is too long", name);
    return 0;
}

/* Whether dir, as realpath() gives it, is a process's table of open
 * descriptors: /proc/PID/fd or /proc/PID/task/TID/fd (what /proc/self/fd
 * and /dev/fd lead to); *own: it is this process's. */
static bool is_descriptor_table(const char *dir, bool *own)
{
    const char *p = dir;
    if (strncmp(p, "/proc/", 6) != 0 || strspn(p + 6, "0123456789") == 0)
        return false;
    *own = strtol(p + 6, NULL, 10) == (long)getpid();
    p += 6 + strspn(p + 6, "0123456789");
    if (strncmp(p, "/task/", 6) == 0) {
        if (strspn(p + 6, "0123456789") == 0)
            return false;
        p += 6 + strspn(p + 6, "0123456789");
    }
    return strcmp(p, "/fd") == 0;
}

/*
 * Whether name, or a link on the way from it, is an entry of a descriptor
 * table (/dev/stdout, /dev/fd/N, /proc/self/fd/N).  What the descriptor
 * has open, a pipe or a file the shell redirected to, is written through
 * it: the link to a pipe cannot be followed by name, and a file reached so
 * must not be replaced by another under its name.  *fd: the descriptor
 * when the table is this process's (the one to write through, sharing its
 * offset with what else the program writes there), else -1.
 */
static bool names_a_descriptor(const char *name, int *fd)
{
    *fd = -1;
    char cur[HX_HOST_OUT_PATH_MAX], dir[HX_HOST_OUT_PATH_MAX], target[HX_HOST_OUT_PATH_MAX];
    if (strlen(name) >= sizeof cur)
        return false;
    memcpy(cur, name, strlen(name) + 1);
    for (int hop = 0; hop < 40; hop++) { /* the kernel's own limit on links in a row */
        const char *slash = strrchr(cur, '/');
        size_t n = slash == NULL ? 0 : slash == cur ? 1 : (size_t)(slash - cur);
        memcpy(dir, slash == NULL ? "." : cur, slash == NULL ? 1 : n);
        dir[slash == NULL ? 1 : n] = '\0';
        char *rdir = realpath(dir, NULL);
        bool own = false, table = rdir != NULL && is_descriptor_table(rdir, &own);
        free(rdir);
        if (table) {
            const char *base = slash != NULL ? slash + 1 : cur;
            if (own && base[0] != '\0' && strspn(base, "0123456789") == strlen(base) &&
                strlen(base) < 10)
                *fd = atoi(base);
            return true;
        }
        struct stat st;
        if (lstat(cur, &st) != 0 || !S_ISLNK(st.st_mode))
            return false;
        ssize_t len = readlink(cur, target, sizeof target);
        if (len <= 0 || (size_t)len >= sizeof target)
            return false;
        target[len] = '\0';
        int w = target[0] == '/' ? snprintf(cur, sizeof cur, "%s", target)
                                 : snprintf(cur, sizeof cur, "%s/%s", dir, target);
        if (w < 0 || (size_t)w >= sizeof cur)
            return false;
    }
    return false;
}

/* hx_host_out_resolve(), and in *fd the descriptor to write through
 * (names_a_descriptor()), else -1. */
static int resolve(const char *name, char *path, size_t path_size, bool *direct, int *fd,
                   char *msg, size_t msg_size)
{
    struct stat st;
    *direct = false;
    *fd = -1;
    if (name[0] == '\0')
        return fail(-EINVAL, msg, msg_size, "'': an empty file name");
    if (names_a_descriptor(name, fd)) {
        if (stat(name, &st) != 0) {
            int e = errno; /* ENOENT: a descriptor not open */
            return fail(-e, msg, msg_size, "%s: %s", name, strerror(e));
        }
        if (S_ISDIR(st.st_mode))
            return fail(-EISDIR, msg, msg_size, "%s: is a directory", name);
        if (access(name, W_OK) != 0) {
            int e = errno;
            return fail(-e, msg, msg_size, "%s: cannot be written: %s", name, strerror(e));
        }
        *direct = true;
        return absolute(name, path, path_size, msg, msg_size);
    }
    if (lstat(name, &st) == 0 && S_ISLNK(st.st_mode)) {
        /* the file the link names is replaced, not the link */
        char *real = realpath(name, NULL);
        if (real == NULL) {
            int e = errno;
            return fail(-e, msg, msg_size, "%s: a link that cannot be followed: %s", name,
                        strerror(e));
        }
        size_t len = strlen(real);
        if (len < path_size)
            memcpy(path, real, len + 1);
        free(real);
        if (len >= path_size)
            return fail(-ENAMETOOLONG, msg, msg_size, "%s: the name is too long", name);
    } else {
        int rc = absolute(name, path, path_size, msg, msg_size);
        if (rc != 0)
            return rc;
    }
    if (stat(path, &st) != 0) {
        int e = errno;
        return e == ENOENT ? 0 : fail(-e, msg, msg_size, "%s: %s", name, strerror(e));
    }
    if (S_ISDIR(st.st_mode))
        return fail(-EISDIR, msg, msg_size, "%s: is a directory", name);
    /* replaced by a rename, a file not writable would be overwritten anyway */
    if (access(path, W_OK) != 0) {
        int e = errno;
        return fail(-e, msg, msg_size, "%s: cannot be overwritten: %s", name, strerror(e));
    }
    *direct = !S_ISREG(st.st_mode);
    return 0;
}

int hx_host_out_resolve(const char *name, char *path, size_t path_size, bool *direct, char *msg,
                        size_t msg_size)
{
    int fd;
    return resolve(name, path, path_size, direct, &fd, msg, msg_size);
}

/* DIR/.BASE.part-XXXXXX then suffix beside path (absolute, as resolved),
 * created (mode 0600); its descriptor, or a negative errno with msg. */
static int make_temp(const char *name, const char *path, const char *suffix, char *file,
                     size_t file_size, char *msg, size_t msg_size)
{
    const char *slash = strrchr(path, '/');
    int dlen = (int)(slash - path);
    if ((size_t)snprintf(file, file_size, "%.*s/.%s.part-XXXXXX%s", dlen, path, slash + 1,
                         suffix) >= file_size) {
        file[0] = '\0';
        return fail(-ENAMETOOLONG, msg, msg_size, "%s: the name is too long", name);
    }
    int fd = mkstemps(file, (int)strlen(suffix));
    if (fd < 0) {
        int e = errno;
        file[0] = '\0';
        return fail(-e, msg, msg_size, "%s: cannot create a file in %.*s: %s", name,
                    dlen > 0 ? dlen : 1, path, strerror(e));
    }
    return fd;
}

int hx_host_out_open(hx_host_out *o, const char *name, const char *suffix, char *msg,
                     size_t msg_size)
{
    memset(o, 0, sizeof *o);
    if (strlen(name) >= sizeof o->name)
        return fail(-ENAMETOOLONG, msg, msg_size, "%.80s...: the name is too long", name);
    int desc;
    int rc = resolve(name, o->path, sizeof o->path, &o->direct, &desc, msg, msg_size);
    if (rc == 0 && o->direct) {
        /* by the name given: a writer that picks the format from the
         * extension sees that of the name, not the device's */
        rc = absolute(name, o->file, sizeof o->file, msg, msg_size);
        /* One of this process's descriptors is written through a copy of it,
         * at the offset it shares with what else goes there (a log on
         * /dev/stdout beside the program's messages: "> file" and ">> file"
         * as the shell opened them); any other name is appended to, which
         * a device or FIFO does not mind. */
        int copy = rc == 0 && desc >= 0 ? dup(desc) : -1;
        if (rc == 0 && (desc >= 0 ? (copy < 0 || (o->f = fdopen(copy, "w")) == NULL)
                                : (o->f = fopen(o->file, "a")) == NULL)) {
            int e = errno;
            if (copy >= 0)
                close(copy);
            rc = fail(-e, msg, msg_size, "%s: cannot open: %s", name, strerror(e));
        }
    } else if (rc == 0) {
        int fd = make_temp(name, o->path, suffix != NULL ? suffix : "", o->file, sizeof o->file,
                           msg, msg_size);
        if (fd < 0) {
            rc = fd;
        } else {
            /* the owner and mode fopen() would leave: the replaced file's, or a
             * new one's */
            struct stat st;
            mode_t mode = 0;
            int e = 0;
            if (stat(o->path, &st) == 0) {
                /* Only root may give a file away (EPERM; EINVAL: an id not
                 * mapped in this user namespace).  Otherwise the file stays
                 * the writer's, and a setuid, setgid or sticky bit meant for
                 * another owner is not handed to this one. */
                if (fchown(fd, st.st_uid, st.st_gid) == 0)
                    mode = st.st_mode & 07777;
                else if (errno == EPERM || errno == EINVAL)
                    mode = st.st_mode & 0777;
                else
                    e = errno;
            } else {
                mode_t mask = umask(0);
                umask(mask);
                mode = 0666 & ~mask;
            }
            if (e == 0 && fchmod(fd, mode) != 0)
                e = errno;
            if (e == 0 && (o->f = fdopen(fd, "w")) == NULL)
                e = errno;
            if (e != 0) {
                rc = fail(-e, msg, msg_size, "%s: cannot open %s: %s", name, o->file,
                          strerror(e));
                close(fd);
                unlink(o->file);
            }
        }
    }
    if (rc != 0) {
        memset(o, 0, sizeof *o);
        return rc;
    }
    memcpy(o->name, name, strlen(name) + 1);
    return 0;
}

int hx_host_out_printf(hx_host_out *o, const char *fmt, ...)
{
    if (o->f == NULL && o->err == 0)
        return -EBADF;
    if (o->err != 0)
        return -o->err;
    va_list ap;
    va_start(ap, fmt);
    errno = 0;
    int n = vfprintf(o->f, fmt, ap);
    va_end(ap);
    if (n < 0)
        o->err = stdio_errno();
    return -o->err;
}

int hx_host_out_flush(hx_host_out *o)
{
    if (o->f != NULL && o->err == 0) {
        errno = 0;
        /* ferror: a write straight to o->f failed earlier */
        if (fflush(o->f) != 0 || ferror(o->f))
            o->err = stdio_errno();
    }
    return -o->err;
}

void hx_host_out_error(const hx_host_out *o, char *msg, size_t msg_size)
{
    fail(0, msg, msg_size, "%s: write failed: %s", o->name, strerror(o->err));
}

int hx_host_out_close(hx_host_out *o, char *msg, size_t msg_size)
{
    if (o->f != NULL) {
        hx_host_out_flush(o);
        errno = 0;
        /* a device or a FIFO has nothing to sync (EINVAL) */
        if (o->err == 0 && !o->direct && fsync(fileno(o->f)) != 0)
            o->err = stdio_errno();
        errno = 0;
        if (fclose(o->f) != 0 && o->err == 0)
            o->err = stdio_errno();
        o->f = NULL;
    }
    if (o->err != 0) {
        hx_host_out_error(o, msg, msg_size);
        return -o->err;
    }
    return 0;
}

/* fsync the directory of path (absolute), which makes a rename in it
 * durable; 0 or a negative errno. */
static int sync_dir(const char *path)
{
    char dir[HX_HOST_OUT_PATH_MAX];
    const char *slash = strrchr(path, '/');
    size_t n = slash == path ? 1 : (size_t)(slash - path);
    memcpy(dir, path, n);
    dir[n] = '\0';
    int fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0)
        return -errno;
    /* EINVAL: a file system that cannot sync a directory, so nothing to wait for */
    int rc = fsync(fd) != 0 && errno != EINVAL ? -errno : 0;
    if (close(fd) != 0 && rc == 0)
        rc = -errno;
    return rc;
}

int hx_host_out_commit(hx_host_out *o, char *msg, size_t msg_size)
{
    int rc = hx_host_out_close(o, msg, msg_size);
    if (rc != 0 || o->file[0] == '\0')
        return rc;
    if (!o->direct && rename(o->file, o->path) != 0) {
        int e = errno;
        return fail(-e, msg, msg_size, "%s: cannot rename %s to it: %s", o->name, o->file,
                    strerror(e));
    }
    o->file[0] = '\0';
    rc = o->direct ? 0 : sync_dir(o->path);
    if (rc != 0)
        return fail(rc, msg, msg_size, "%s: written and in place, but its directory could "
                    "not be synced, so a crash may still undo the rename: %s", o->name,
                    strerror(-rc));
    return 0;
}

void hx_host_out_discard(hx_host_out *o)
{
    if (o->f != NULL)
        fclose(o->f);
    o->f = NULL;
    if (o->file[0] != '\0' && !o->direct)
        unlink(o->file);
    o->file[0] = '\0';
}

int hx_host_out_commit_set(hx_host_out *set, int n, char *msg, size_t msg_size)
{
    int pending = 0;
    for (int i = 0; i < n; i++) {
        int rc = hx_host_out_close(&set[i], msg, msg_size);
        if (rc != 0) {
            append(msg, msg_size, "; no file of the set was replaced");
            return rc;
        }
        pending += set[i].file[0] != '\0';
    }
    int done = 0;
    for (int i = 0; i < n; i++) {
        if (set[i].file[0] == '\0')
            continue;
        int rc = hx_host_out_commit(&set[i], msg, msg_size);
        if (rc != 0) {
            if (done > 0)
                append(msg, msg_size, "; the %d file%s before it in the set of %d %s already "
                       "replaced", done, done == 1 ? "" : "s", pending, done == 1 ? "was" : "were");
            return rc;
        }
        done++;
    }
    return 0;
}

void hx_host_out_discard_set(hx_host_out *set, int n)
{
    for (int i = 0; i < n; i++)
        hx_host_out_discard(&set[i]);
}

int hx_host_out_probe(const char *name, char *msg, size_t msg_size)
{
    char path[HX_HOST_OUT_PATH_MAX], file[HX_HOST_OUT_PATH_MAX];
    bool direct;
    int rc = hx_host_out_resolve(name, path, sizeof path, &direct, msg, msg_size);
    if (rc != 0 || direct) /* a device or FIFO is written in place: nothing to create */
        return rc;
    int fd = make_temp(name, path, "", file, sizeof file, msg, msg_size);
    if (fd < 0)
        return fd;
    close(fd);
    unlink(file);
    return 0;
}

int hx_host_stdout_status(bool final)
{
    errno = 0;
    /* flushing again gives the reason (errno) of a write that failed earlier */
    int bad = fflush(stdout) != 0 || ferror(stdout);
    int e = errno;
    /* A write that failed in an earlier call (a text longer than the
     * buffer) left no errno; an empty write asks the descriptor again,
     * which names the reason for a device such as /dev/full. */
    if (bad && e == 0 && write(STDOUT_FILENO, "", 0) < 0)
        e = errno;
    if (final && fclose(stdout) != 0 && !bad) {
        bad = 1;
        e = errno;
    }
    return bad ? -(e != 0 ? e : EIO) : 0;
}

int hx_host_stdout_report(const char *prog, const char *what, bool final)
{
    int rc = hx_host_stdout_status(final);
    if (rc != 0)
        fprintf(stderr, "%s: standard output: cannot write %s: %s\n", prog, what, strerror(-rc));
    return rc;
}
