/*
 * Output files that never leave their name half-written
 * (hexavis/drivers/host_out.h), in a scratch folder: a commit replaces the
 * old file (keeping its mode, and as root its owner) and leaves nothing
 * else, and says when the directory could not be synced, a discard leaves it
 * byte for byte, a write that fails (a full disk, by the file-size limit:
 * EFBIG) is reported and replaces nothing, a device or FIFO is written in
 * place (and probed without creating anything), so is a name that leads
 * to an open descriptor (appended to), a name that cannot be
 * written is refused at open, and a set is renamed only when every member
 * is complete.  Expected values are the bytes
 * written here, the modes set here (0666 less a umask of 022 is 0644), the
 * errno values of the C library and their texts.
 */
#include "hx_test.h"

#include "hexavis/drivers/host_out.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

static char scratch[64];
static char msg[3 * HX_HOST_OUT_PATH_MAX];

static int scratch_make(void **state)
{
    (void)state;
    snprintf(scratch, sizeof scratch, "/tmp/test_host_out-XXXXXX");
    return mkdtemp(scratch) == NULL ? -1 : 0;
}

static int remove_one(const char *path, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb;
    (void)ftw;
    return flag == FTW_DP ? rmdir(path) : unlink(path);
}

static int scratch_remove(void **state)
{
    (void)state;
    return nftw(scratch, remove_one, 8, FTW_DEPTH | FTW_PHYS);
}

/* scratch/rel */
static const char *at(const char *rel)
{
    static char paths[4][HX_HOST_OUT_PATH_MAX];
    static int next;
    char *p = paths[next++ % 4];
    snprintf(p, HX_HOST_OUT_PATH_MAX, "%s/%s", scratch, rel);
    return p;
}

static void put(const char *path, const void *bytes, size_t n)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(bytes, 1, n, f), n);
    assert_int_equal(fclose(f), 0);
}

/* path holds exactly the n bytes */
static void assert_holds(const char *path, const void *bytes, size_t n)
{
    char got[256];
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    size_t k = fread(got, 1, sizeof got, f);
    fclose(f);
    assert_int_equal(k, n);
    assert_memory_equal(got, bytes, n);
}

/* How many names in folder d begin with prefix ("": all but "." and ".."). */
static int names_in(const char *d, const char *prefix)
{
    DIR *dh = opendir(d);
    assert_non_null(dh);
    int n = 0;
    for (struct dirent *e; (e = readdir(dh)) != NULL;)
        if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0)
            n += strncmp(e->d_name, prefix, strlen(prefix)) == 0;
    closedir(dh);
    return n;
}

/* Open a device, which must be written in place: were it taken for a file,
 * the commit would replace it, so o is discarded before the case fails. */
static int open_device(hx_host_out *o, const char *dev)
{
    struct stat st;
    if (stat(dev, &st) != 0 || !S_ISCHR(st.st_mode) || access(dev, W_OK) != 0)
        return -1;
    assert_int_equal(hx_host_out_open(o, dev, NULL, msg, sizeof msg), 0);
    if (!o->direct) {
        hx_host_out_discard(o);
        fail_msg("%s taken for a regular file", dev);
    }
    assert_string_equal(o->file, dev);
    return 0;
}

/* ---- one file ----------------------------------------------------------- */

static void commit_replaces_the_file_and_keeps_its_mode(void **state)
{
    (void)state;
    static hx_host_out o;
    put(at("run.csv"), "precious\n", 9);
    assert_int_equal(chmod(at("run.csv"), 0640), 0);
    assert_int_equal(hx_host_out_open(&o, at("run.csv"), NULL, msg, sizeof msg), 0);
    assert_false(o.direct);
    assert_int_equal(names_in(scratch, ".run.csv.part-"), 1); /* the temporary, beside it */
    assert_int_equal(hx_host_out_printf(&o, "a,%d\n", 1), 0);
    assert_int_equal(hx_host_out_printf(&o, "b,%s\n", "2"), 0);
    assert_int_equal(hx_host_out_flush(&o), 0);
    assert_holds(at("run.csv"), "precious\n", 9); /* not before the commit */
    assert_int_equal(hx_host_out_commit(&o, msg, sizeof msg), 0);
    assert_holds(at("run.csv"), "a,1\nb,2\n", 8);
    struct stat st;
    assert_int_equal(stat(at("run.csv"), &st), 0);
    assert_int_equal(st.st_mode & 07777, 0640);
    assert_int_equal(names_in(scratch, ""), 1);
}

static void new_file_gets_the_mode_fopen_gives(void **state)
{
    (void)state;
    static hx_host_out o;
    mode_t was = umask(022);
    int rc = hx_host_out_open(&o, at("new.txt"), NULL, msg, sizeof msg);
    umask(was);
    assert_int_equal(rc, 0);
    assert_int_equal(hx_host_out_printf(&o, "x"), 0);
    assert_int_equal(hx_host_out_commit(&o, msg, sizeof msg), 0);
    struct stat st;
    assert_int_equal(stat(at("new.txt"), &st), 0);
    assert_int_equal(st.st_mode & 07777, 0644);
    assert_holds(at("new.txt"), "x", 1);
}

static void suffix_ends_the_temporary(void **state)
{
    (void)state;
    static hx_host_out o;
    assert_int_equal(hx_host_out_open(&o, at("left.png"), ".png", msg, sizeof msg), 0);
    const char *want = at(".left.png.part-");
    size_t n = strlen(o.file);
    assert_memory_equal(o.file, want, strlen(want));
    assert_int_equal(n, strlen(want) + 6 + 4); /* mkstemps' six characters */
    assert_string_equal(o.file + n - 4, ".png");
    hx_host_out_discard(&o);
    assert_int_equal(names_in(scratch, ""), 0);
}

static void discard_leaves_the_file_byte_for_byte(void **state)
{
    (void)state;
    static hx_host_out o;
    static const unsigned char old[] = {'o', 'l', 'd', 0, 0xff, '\n', 0x80};
    put(at("data.bin"), old, sizeof old);
    assert_int_equal(hx_host_out_open(&o, at("data.bin"), NULL, msg, sizeof msg), 0);
    assert_int_equal(hx_host_out_printf(&o, "new content\n"), 0);
    assert_int_equal(hx_host_out_flush(&o), 0);
    hx_host_out_discard(&o);
    assert_holds(at("data.bin"), old, sizeof old);
    assert_int_equal(names_in(scratch, ""), 1);
    /* nothing pending: a second discard or a commit does nothing */
    hx_host_out_discard(&o);
    assert_int_equal(hx_host_out_commit(&o, msg, sizeof msg), 0);
    assert_holds(at("data.bin"), old, sizeof old);
}

/* A full disk, by the file-size limit: 4000 bytes allowed, 9000 written. */
static void failed_write_is_reported_and_replaces_nothing(void **state)
{
    (void)state;
    static hx_host_out o;
    static char buf[1024];
    put(at("run.csv"), "precious\n", 9);
    assert_int_equal(hx_host_out_open(&o, at("run.csv"), NULL, msg, sizeof msg), 0);
    setvbuf(o.f, buf, _IOFBF, sizeof buf);
    struct rlimit old, small;
    assert_int_equal(getrlimit(RLIMIT_FSIZE, &old), 0);
    small = old;
    small.rlim_cur = 4000;
    void (*was)(int) = signal(SIGXFSZ, SIG_IGN);
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &small), 0);
    int first = 0;
    for (int i = 0; i < 1000; i++) {
        int rc = hx_host_out_printf(&o, "%08d\n", i); /* 9 bytes a row */
        if (first == 0)
            first = rc;
    }
    int closed = hx_host_out_close(&o, msg, sizeof msg);
    setrlimit(RLIMIT_FSIZE, &old);
    signal(SIGXFSZ, was);
    assert_int_equal(first, -EFBIG);
    assert_int_equal(o.err, EFBIG);
    assert_int_equal(closed, -EFBIG);
    char want[HX_HOST_OUT_PATH_MAX + 100];
    snprintf(want, sizeof want, "%s: write failed: %s", at("run.csv"), strerror(EFBIG));
    assert_string_equal(msg, want);
    /* what was written stays in the temporary until discarded */
    struct stat st;
    assert_int_equal(stat(o.file, &st), 0);
    assert_true(st.st_size > 0 && st.st_size <= 4000);
    assert_int_equal(hx_host_out_commit(&o, msg, sizeof msg), -EFBIG);
    assert_holds(at("run.csv"), "precious\n", 9);
    hx_host_out_discard(&o);
    assert_int_equal(names_in(scratch, ""), 1);
    assert_holds(at("run.csv"), "precious\n", 9);
}

static void devices_are_written_in_place(void **state)
{
    (void)state;
    static hx_host_out o;
    assert_int_equal(open_device(&o, "/dev/null"), 0);
    assert_int_equal(hx_host_out_printf(&o, "t_s,cycle\n"), 0);
    assert_int_equal(hx_host_out_commit(&o, msg, sizeof msg), 0);
    struct stat st;
    assert_int_equal(stat("/dev/null", &st), 0);
    assert_true(S_ISCHR(st.st_mode));
    /* through a link, the name the writer gets keeps the link's extension */
    assert_int_equal(symlink("/dev/null", at("null.png")), 0);
    assert_int_equal(hx_host_out_open(&o, at("null.png"), ".png", msg, sizeof msg), 0);
    if (!o.direct) {
        hx_host_out_discard(&o);
        fail_msg("a link to /dev/null taken for a regular file");
    }
    assert_string_equal(o.file, at("null.png"));
    assert_string_equal(o.path, "/dev/null");
    assert_int_equal(hx_host_out_commit(&o, msg, sizeof msg), 0);
    assert_int_equal(lstat(at("null.png"), &st), 0);
    assert_true(S_ISLNK(st.st_mode));
    assert_int_equal(stat("/dev/null", &st), 0);
    assert_true(S_ISCHR(st.st_mode));
    if (open_device(&o, "/dev/full") != 0)
        skip();
    assert_int_equal(hx_host_out_printf(&o, "t_s,cycle\n"), 0); /* buffered */
    assert_int_equal(hx_host_out_flush(&o), -ENOSPC);
    char want[100];
    snprintf(want, sizeof want, "/dev/full: write failed: %s", strerror(ENOSPC));
    hx_host_out_error(&o, msg, sizeof msg);
    assert_string_equal(msg, want);
    assert_int_equal(hx_host_out_commit(&o, msg, sizeof msg), -ENOSPC);
    assert_string_equal(msg, want);
    hx_host_out_discard(&o);
    assert_int_equal(stat("/dev/full", &st), 0);
    assert_true(S_ISCHR(st.st_mode));
}

/* A name that leads to an open descriptor (/dev/fd/N, /proc/self/fd/N, or
 * a link to one, as /dev/stdout is) is written through it: a pipe gets the
 * bytes (its link cannot be followed by name), and a file the descriptor
 * has open for appending keeps what it held and stays the same file. */
static void descriptor_names_are_written_through(void **state)
{
    (void)state;
    static hx_host_out o;
    char name[64];
    int p[2];
    assert_int_equal(pipe(p), 0);
    snprintf(name, sizeof name, "/dev/fd/%d", p[1]);
    assert_int_equal(hx_host_out_open(&o, name, NULL, msg, sizeof msg), 0);
    assert_true(o.direct);
    assert_int_equal(hx_host_out_printf(&o, "through the pipe\n"), 0);
    assert_int_equal(hx_host_out_commit(&o, msg, sizeof msg), 0);
    assert_int_equal(close(p[1]), 0);
    char got[64];
    assert_int_equal(read(p[0], got, sizeof got), 17);
    assert_memory_equal(got, "through the pipe\n", 17);
    assert_int_equal(close(p[0]), 0);

    put(at("log.txt"), "old\n", 4);
    struct stat before, after;
    assert_int_equal(stat(at("log.txt"), &before), 0);
    int fd = open(at("log.txt"), O_WRONLY | O_APPEND);
    assert_true(fd >= 0);
    snprintf(name, sizeof name, "/proc/self/fd/%d", fd);
    assert_int_equal(symlink(name, at("out")), 0);
    for (int k = 0; k < 2; k++) {
        assert_int_equal(hx_host_out_open(&o, k == 0 ? name : at("out"), NULL, msg, sizeof msg), 0);
        assert_true(o.direct);
        assert_int_equal(hx_host_out_printf(&o, "new %d\n", k), 0);
        assert_int_equal(hx_host_out_commit(&o, msg, sizeof msg), 0);
    }
    assert_int_equal(close(fd), 0);
    assert_holds(at("log.txt"), "old\nnew 0\nnew 1\n", 16);
    assert_int_equal(stat(at("log.txt"), &after), 0);
    assert_true(after.st_ino == before.st_ino);
    assert_int_equal(names_in(scratch, ".log.txt.part-"), 0);

    /* a descriptor opened as "> file" opens it (no O_APPEND), and the
     * program writes there itself too: the log goes between, at the offset
     * they share, and overwrites nothing */
    fd = open(at("shared.txt"), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    assert_true(fd >= 0);
    snprintf(name, sizeof name, "/dev/fd/%d", fd);
    assert_int_equal(write(fd, "mine\n", 5), 5);
    assert_int_equal(hx_host_out_open(&o, name, NULL, msg, sizeof msg), 0);
    assert_int_equal(hx_host_out_printf(&o, "log\n"), 0);
    assert_int_equal(hx_host_out_commit(&o, msg, sizeof msg), 0);
    assert_int_equal(write(fd, "more\n", 5), 5);
    assert_int_equal(close(fd), 0);
    assert_holds(at("shared.txt"), "mine\nlog\nmore\n", 14);

    /* the descriptor closed: nothing open there to write to */
    assert_int_equal(hx_host_out_open(&o, name, NULL, msg, sizeof msg), -ENOENT);
    assert_non_null(strstr(msg, name));
}

static void link_is_followed(void **state)
{
    (void)state;
    static hx_host_out o;
    assert_int_equal(mkdir(at("sub"), 0755), 0);
    put(at("sub/real.csv"), "old\n", 4);
    assert_int_equal(symlink(at("sub/real.csv"), at("link.csv")), 0);
    assert_int_equal(hx_host_out_open(&o, at("link.csv"), NULL, msg, sizeof msg), 0);
    assert_int_equal(names_in(at("sub"), ".real.csv.part-"), 1); /* beside the target */
    assert_int_equal(hx_host_out_printf(&o, "new\n"), 0);
    assert_int_equal(hx_host_out_commit(&o, msg, sizeof msg), 0);
    struct stat st;
    assert_int_equal(lstat(at("link.csv"), &st), 0);
    assert_true(S_ISLNK(st.st_mode));
    assert_holds(at("sub/real.csv"), "new\n", 4);
    assert_int_equal(names_in(at("sub"), ""), 1);
}

static void names_that_cannot_be_written_are_refused_at_open(void **state)
{
    (void)state;
    static hx_host_out o;
    char want[2 * HX_HOST_OUT_PATH_MAX];
    snprintf(want, sizeof want, "%s: directory %s: %s", at("no-such-dir/run.csv"),
             at("no-such-dir"), strerror(ENOENT));
    assert_int_equal(hx_host_out_open(&o, at("no-such-dir/run.csv"), NULL, msg, sizeof msg),
                     -ENOENT);
    assert_string_equal(msg, want);
    assert_null(o.f);
    assert_string_equal(o.file, "");
    hx_host_out_discard(&o); /* as if never opened */
    assert_int_equal(hx_host_out_probe(at("no-such-dir/x.avi"), msg, sizeof msg), -ENOENT);
    hx_assert_contains(msg, strerror(ENOENT));
    assert_int_equal(hx_host_out_open(&o, scratch, NULL, msg, sizeof msg), -EISDIR);
    hx_assert_contains(msg, "is a directory");
    assert_int_equal(hx_host_out_open(&o, at("sub/"), NULL, msg, sizeof msg), -EISDIR);
    assert_int_equal(hx_host_out_open(&o, "", NULL, msg, sizeof msg), -EINVAL);
    put(at("ro.csv"), "ro\n", 3);
    assert_int_equal(chmod(at("ro.csv"), 0444), 0);
    if (access(at("ro.csv"), W_OK) != 0) { /* root may write anything */
        assert_int_equal(hx_host_out_open(&o, at("ro.csv"), NULL, msg, sizeof msg), -EACCES);
        hx_assert_contains(msg, "cannot be overwritten");
    }
    assert_int_equal(names_in(scratch, ""), 1);
    assert_int_equal(hx_host_out_probe(at("x.avi"), msg, sizeof msg), 0);
    assert_int_equal(names_in(scratch, ""), 1); /* the probe is gone */
}

/* Root only: the owner and group of a replaced file can be given back by
 * root alone, and with them the setgid bit is safe to copy. */
static void commit_as_root_keeps_owner_group_and_setgid(void **state)
{
    (void)state;
    static hx_host_out o;
    if (geteuid() != 0)
        skip();
    put(at("shared.csv"), "old\n", 4);
    assert_int_equal(chown(at("shared.csv"), 65534, 65534), 0);
    assert_int_equal(chmod(at("shared.csv"), 02664), 0);
    assert_int_equal(hx_host_out_open(&o, at("shared.csv"), NULL, msg, sizeof msg), 0);
    assert_int_equal(hx_host_out_printf(&o, "new\n"), 0);
    assert_int_equal(hx_host_out_commit(&o, msg, sizeof msg), 0);
    struct stat st;
    assert_int_equal(stat(at("shared.csv"), &st), 0);
    assert_int_equal(st.st_uid, 65534);
    assert_int_equal(st.st_gid, 65534);
    assert_int_equal(st.st_mode & 07777, 02664);
    assert_holds(at("shared.csv"), "new\n", 4);
}

/* The rename done, the directory's fsync cannot even start: no descriptor
 * left (RLIMIT_NOFILE at the lowest free one). */
static void commit_says_when_the_directory_cannot_be_synced(void **state)
{
    (void)state;
    static hx_host_out o;
    put(at("run.csv"), "old\n", 4);
    assert_int_equal(hx_host_out_open(&o, at("run.csv"), NULL, msg, sizeof msg), 0);
    assert_int_equal(hx_host_out_printf(&o, "new\n"), 0);
    assert_int_equal(hx_host_out_close(&o, msg, sizeof msg), 0);
    int lowest = open(scratch, O_RDONLY | O_DIRECTORY);
    assert_true(lowest >= 0);
    close(lowest);
    struct rlimit old, none;
    assert_int_equal(getrlimit(RLIMIT_NOFILE, &old), 0);
    none = old;
    none.rlim_cur = (rlim_t)lowest;
    assert_int_equal(setrlimit(RLIMIT_NOFILE, &none), 0);
    int rc = hx_host_out_commit(&o, msg, sizeof msg);
    setrlimit(RLIMIT_NOFILE, &old);
    assert_int_equal(rc, -EMFILE);
    hx_assert_contains(msg, "run.csv: written and in place, but its directory could not be synced");
    hx_assert_contains(msg, strerror(EMFILE));
    assert_holds(at("run.csv"), "new\n", 4);
    assert_string_equal(o.file, ""); /* nothing pending: the temporary is the file now */
    hx_host_out_discard(&o);
    assert_int_equal(names_in(scratch, ""), 1);
    assert_holds(at("run.csv"), "new\n", 4);
}

/* Probing name leaves the scratch folder as it was: the folder's time set
 * back first, since a temporary created and removed would leave no name
 * but would move the time. */
static void assert_probe_creates_nothing(const char *name)
{
    static const struct timespec then[2] = { { 1000000000, 0 }, { 1000000000, 0 } };
    assert_int_equal(utimensat(AT_FDCWD, scratch, then, 0), 0);
    assert_int_equal(hx_host_out_probe(name, msg, sizeof msg), 0);
    struct stat st;
    assert_int_equal(stat(scratch, &st), 0);
    assert_int_equal(st.st_mtim.tv_sec, 1000000000);
    assert_int_equal(st.st_mtim.tv_nsec, 0);
    assert_int_equal(names_in(scratch, ""), 1);
}

static void probe_of_a_fifo_creates_nothing(void **state)
{
    (void)state;
    assert_int_equal(mkfifo(at("fifo"), 0600), 0);
    assert_probe_creates_nothing(at("fifo"));
}

/* A device node of the scratch folder's own (the numbers of /dev/null);
 * mknod needs root. */
static void probe_of_a_device_creates_nothing(void **state)
{
    (void)state;
    if (geteuid() != 0)
        skip();
    assert_int_equal(mknod(at("null"), S_IFCHR | 0666, makedev(1, 3)), 0);
    assert_probe_creates_nothing(at("null"));
}

/* ---- a set -------------------------------------------------------------- */

static void set_commits_every_member(void **state)
{
    (void)state;
    static hx_host_out set[4]; /* set[2] not wanted: never opened */
    put(at("a.dat"), "old a\n", 6);
    assert_int_equal(hx_host_out_open(&set[0], at("a.dat"), NULL, msg, sizeof msg), 0);
    assert_int_equal(hx_host_out_open(&set[1], at("b.png"), ".png", msg, sizeof msg), 0);
    assert_int_equal(hx_host_out_open(&set[3], at("c.gp"), NULL, msg, sizeof msg), 0);
    assert_int_equal(hx_host_out_printf(&set[0], "new a\n"), 0);
    put(set[1].file, "by name\n", 8); /* a writer that takes the file's name */
    assert_int_equal(hx_host_out_printf(&set[3], "plot\n"), 0);
    assert_int_equal(names_in(scratch, ""), 4);
    assert_int_equal(hx_host_out_commit_set(set, 4, msg, sizeof msg), 0);
    assert_holds(at("a.dat"), "new a\n", 6);
    assert_holds(at("b.png"), "by name\n", 8);
    assert_holds(at("c.gp"), "plot\n", 5);
    hx_host_out_discard_set(set, 4); /* nothing left to remove */
    assert_int_equal(names_in(scratch, ""), 3);
    assert_holds(at("a.dat"), "new a\n", 6);
}

static void set_with_a_failed_write_replaces_none(void **state)
{
    (void)state;
    static hx_host_out set[2];
    if (open_device(&set[1], "/dev/full") != 0)
        skip();
    put(at("a.dat"), "old a\n", 6);
    assert_int_equal(hx_host_out_open(&set[0], at("a.dat"), NULL, msg, sizeof msg), 0);
    assert_int_equal(hx_host_out_printf(&set[0], "new a\n"), 0);
    assert_int_equal(hx_host_out_printf(&set[1], "x\n"), 0);
    assert_int_equal(hx_host_out_commit_set(set, 2, msg, sizeof msg), -ENOSPC);
    hx_assert_contains(msg, "/dev/full: write failed: ");
    hx_assert_contains(msg, "no file of the set was replaced");
    assert_holds(at("a.dat"), "old a\n", 6);
    hx_host_out_discard_set(set, 2);
    assert_int_equal(names_in(scratch, ""), 1);
    assert_holds(at("a.dat"), "old a\n", 6);
}

/* A rename that fails after the one before it succeeded: a directory put in
 * the second member's place once it is open. */
static void set_says_what_a_late_failure_left_replaced(void **state)
{
    (void)state;
    static hx_host_out set[2];
    put(at("a.dat"), "old a\n", 6);
    assert_int_equal(hx_host_out_open(&set[0], at("a.dat"), NULL, msg, sizeof msg), 0);
    assert_int_equal(hx_host_out_open(&set[1], at("b.dat"), NULL, msg, sizeof msg), 0);
    assert_int_equal(mkdir(at("b.dat"), 0755), 0);
    assert_int_equal(hx_host_out_printf(&set[0], "new a\n"), 0);
    assert_int_equal(hx_host_out_printf(&set[1], "new b\n"), 0);
    assert_int_equal(hx_host_out_commit_set(set, 2, msg, sizeof msg), -EISDIR);
    hx_assert_contains(msg, at("b.dat"));
    hx_assert_contains(msg, strerror(EISDIR));
    hx_assert_contains(msg, "the 1 file before it in the set of 2 was already replaced");
    assert_holds(at("a.dat"), "new a\n", 6);
    hx_host_out_discard_set(set, 2);
    assert_int_equal(names_in(scratch, ""), 2); /* a.dat and the directory */
    rmdir(at("b.dat"));
}

/* each case in a scratch folder of its own */
static const struct CMUnitTest tests[] = {
    cmocka_unit_test_setup_teardown(commit_replaces_the_file_and_keeps_its_mode, scratch_make,
                                    scratch_remove),
    cmocka_unit_test_setup_teardown(new_file_gets_the_mode_fopen_gives, scratch_make,
                                    scratch_remove),
    cmocka_unit_test_setup_teardown(suffix_ends_the_temporary, scratch_make, scratch_remove),
    cmocka_unit_test_setup_teardown(discard_leaves_the_file_byte_for_byte, scratch_make,
                                    scratch_remove),
    cmocka_unit_test_setup_teardown(failed_write_is_reported_and_replaces_nothing, scratch_make,
                                    scratch_remove),
    cmocka_unit_test_setup_teardown(devices_are_written_in_place, scratch_make, scratch_remove),
    cmocka_unit_test_setup_teardown(descriptor_names_are_written_through, scratch_make,
                                    scratch_remove),
    cmocka_unit_test_setup_teardown(link_is_followed, scratch_make, scratch_remove),
    cmocka_unit_test_setup_teardown(names_that_cannot_be_written_are_refused_at_open,
                                    scratch_make, scratch_remove),
    cmocka_unit_test_setup_teardown(commit_as_root_keeps_owner_group_and_setgid, scratch_make,
                                    scratch_remove),
    cmocka_unit_test_setup_teardown(commit_says_when_the_directory_cannot_be_synced,
                                    scratch_make, scratch_remove),
    cmocka_unit_test_setup_teardown(probe_of_a_fifo_creates_nothing, scratch_make,
                                    scratch_remove),
    cmocka_unit_test_setup_teardown(probe_of_a_device_creates_nothing, scratch_make,
                                    scratch_remove),
    cmocka_unit_test_setup_teardown(set_commits_every_member, scratch_make, scratch_remove),
    cmocka_unit_test_setup_teardown(set_with_a_failed_write_replaces_none, scratch_make,
                                    scratch_remove),
    cmocka_unit_test_setup_teardown(set_says_what_a_late_failure_left_replaced, scratch_make,
                                    scratch_remove),
};

HX_TEST_MAIN("host_out", tests)
