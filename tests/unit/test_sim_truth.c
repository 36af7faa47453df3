/* The simulator's ground truth in shared memory (sim/truth.h): a writer and
 * readers in this process on one POSIX shm object, the sequence lock's
 * odd/retry behaviour, and a concurrent writer thread whose samples carry
 * one counter in every field, so a torn copy shows as fields that disagree.
 * Also the truth CSV (sim/truth_csv.h): renamed when whole, left in its
 * temporary when the rename fails, never touching what other runs left,
 * through a link to the file it names, directly to a FIFO. */
#include "hx_test.h"

#include "truth.h"
#include "truth_csv.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

static void unique_name(char *buf, size_t n, const char *what)
{
    snprintf(buf, n, "/hx-truth-test-%ld-%s", (long)getpid(), what);
}

/* Every field of sample k derived from k alone. */
static hx_truth_sample sample_k(uint32_t k)
{
    hx_truth_sample s;
    memset(&s, 0, sizeof s);
    s.sim_time_ns = (uint64_t)k * 1000000u;
    s.published_mono_ns = (uint64_t)k + 7u;
    s.step = k;
    s.plate.x_mm = (float)k;
    s.plate.y_mm = (float)k;
    s.plate.z_mm = (float)k;
    s.plate.alpha_rad = (float)k;
    s.plate.beta_rad = (float)k;
    s.plate.gamma_rad = (float)k;
    for (int i = 0; i < HX_KIN_ARMS; i++) {
        s.arm_rad[i] = (float)k;
        s.motor_rad[i] = (float)k;
    }
    s.pose_valid = (int32_t)k;
    return s;
}

static bool consistent(const hx_truth_sample *s)
{
    uint32_t k = (uint32_t)s->step;
    hx_truth_sample want = sample_k(k);
    return memcmp(s, &want, sizeof want) == 0;
}

static void round_trip(void **state)
{
    (void)state;
    char name[64];
    unique_name(name, sizeof name, "rt");
    hx_truth_writer w;
    hx_truth_reader r;
    hx_truth_sample got;
    assert_int_equal(hx_truth_writer_open(&w, name), 0);
    assert_int_equal(hx_truth_reader_open(&r, name), 0);
    assert_int_equal(hx_truth_read(&r, &got), -ENODATA);

    hx_truth_sample s;
    memset(&s, 0, sizeof s);
    s.sim_time_ns = 1234567890123ull;
    s.published_mono_ns = 42;
    s.step = 617;
    s.plate = (hx_pose){1.5f, -2.25f, 220.125f, 0.01f, -0.02f, 0.03f};
    for (int i = 0; i < HX_KIN_ARMS; i++) {
        s.arm_rad[i] = 0.1f * (float)(i + 1);
        s.motor_rad[i] = -0.1f * (float)(i + 1);
    }
    s.pose_valid = 1;
    hx_truth_publish(&w, &s);
    assert_int_equal(hx_truth_read(&r, &got), 0);
    assert_memory_equal(&got, &s, sizeof s);
    assert_true(got.sim_time_ns == 1234567890123ull);
    hx_assert_near(got.plate.z_mm, 220.125, 0.0);
    hx_assert_near(got.arm_rad[5], 0.6f, 0.0);

    /* A second reader of the same object sees the later sample. */
    s.step = 618;
    s.plate.x_mm = 3.0f;
    hx_truth_publish(&w, &s);
    hx_truth_reader r2;
    assert_int_equal(hx_truth_reader_open(&r2, name), 0);
    assert_int_equal(hx_truth_read(&r2, &got), 0);
    assert_true(got.step == 618);
    hx_assert_near(got.plate.x_mm, 3.0, 0.0);
    assert_int_equal(hx_truth_read(&r, &got), 0);
    assert_true(got.step == 618);

    /* The header readers check: magic, version and an even sequence. */
    assert_int_equal((int)w.shm->magic, (int)0x52545848u);
    assert_int_equal((int)w.shm->version, 1);
    assert_int_equal((int)(w.shm->seq & 1u), 0);
    assert_int_equal((int)w.shm->seq, 4); /* 0 none, 2 after one sample, 4 after two */

    hx_truth_reader_close(&r2);
    hx_truth_reader_close(&r);
    hx_truth_writer_close(&w);
    /* close removed the object */
    assert_int_equal(hx_truth_reader_open(&r, name), -ENOENT);
}

static void odd_sequence_makes_the_reader_retry_then_give_up(void **state)
{
    (void)state;
    char name[64];
    unique_name(name, sizeof name, "odd");
    hx_truth_writer w;
    hx_truth_reader r;
    hx_truth_sample s = sample_k(5), got;
    assert_int_equal(hx_truth_writer_open(&w, name), 0);
    hx_truth_publish(&w, &s);
    assert_int_equal(hx_truth_reader_open(&r, name), 0);

    /* A writer stuck inside an update (e.g. killed there): odd sequence. */
    uint32_t even = w.shm->seq;
    w.shm->seq = even + 1u;
    w.shm->sample.step = 999; /* half-written */
    memset(&got, 0xA5, sizeof got);
    assert_int_equal(hx_truth_read(&r, &got), -EAGAIN);

    /* The update completes: the reader gets the new sample. */
    s = sample_k(6);
    w.shm->seq = even; /* hx_truth_publish continues from the last even value */
    hx_truth_publish(&w, &s);
    assert_int_equal(hx_truth_read(&r, &got), 0);
    assert_memory_equal(&got, &s, sizeof s);

    /* A new writer taking the object over starts clean: no sample yet,
     * not "mid-update". */
    w.shm->seq |= 1u;
    hx_truth_writer w2;
    assert_int_equal(hx_truth_writer_open(&w2, name), 0);
    assert_int_equal(hx_truth_read(&r, &got), -ENODATA);
    hx_truth_publish(&w2, &s);
    assert_int_equal(hx_truth_read(&r, &got), 0);

    hx_truth_reader_close(&r);
    munmap(w.shm, sizeof *w.shm); /* the first writer's mapping only */
    hx_truth_writer_close(&w2);
}

static void foreign_objects_are_refused(void **state)
{
    (void)state;
    char name[64];
    hx_truth_reader r;
    unique_name(name, sizeof name, "none");
    assert_int_equal(hx_truth_reader_open(&r, name), -ENOENT);

    unique_name(name, sizeof name, "small");
    int fd = shm_open(name, O_RDWR | O_CREAT | O_EXCL, 0600);
    assert_true(fd >= 0);
    assert_int_equal(ftruncate(fd, 16), 0);
    assert_int_equal(hx_truth_reader_open(&r, name), -EPROTO);
    /* right size, no magic */
    assert_int_equal(ftruncate(fd, (off_t)sizeof(hx_truth_shm)), 0);
    assert_int_equal(hx_truth_reader_open(&r, name), -EPROTO);
    close(fd);
    shm_unlink(name);

    hx_truth_writer w;
    assert_int_equal(hx_truth_writer_open(&w, "no-slash"), -EINVAL);
}

/* An object the writer cannot size is not left behind: a file size limit
 * below the object's makes ftruncate() fail (EFBIG, SIGXFSZ ignored). */
static void a_failed_open_leaves_no_object(void **state)
{
    (void)state;
    char name[64];
    unique_name(name, sizeof name, "fsize");
    struct rlimit old, small;
    assert_int_equal(getrlimit(RLIMIT_FSIZE, &old), 0);
    small = old;
    small.rlim_cur = 16;
    void (*old_handler)(int) = signal(SIGXFSZ, SIG_IGN);
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &small), 0);
    hx_truth_writer w;
    int rc = hx_truth_writer_open(&w, name);
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &old), 0);
    signal(SIGXFSZ, old_handler);
    assert_int_equal(rc, -EFBIG);
    int fd = shm_open(name, O_RDONLY, 0);
    if (fd >= 0) {
        close(fd);
        shm_unlink(name);
        fail_msg("%s left in /dev/shm after the failed open", name);
    }
    assert_int_equal(errno, ENOENT);
}

/* ---- the truth CSV ---- */

static hx_truth_csv csv; /* over 1 MiB with its buffer: not on the stack */

#define CSV_HEADER                                                              \
    "sync,sim_t_s,x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg,arm1_deg,arm2_deg," \
    "arm3_deg,arm4_deg,arm5_deg,arm6_deg,motor1_deg,motor2_deg,motor3_deg,"      \
    "motor4_deg,motor5_deg,motor6_deg,pose_valid\n"

static bool exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

static void put_file(const char *dir, const char *name, const char *text)
{
    char path[128];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    assert_true(fputs(text, f) >= 0);
    assert_int_equal(fclose(f), 0);
}

/* dir/name holds exactly text. */
static void assert_file_is(const char *dir, const char *name, const char *text)
{
    char path[128], buf[1024];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "r");
    if (f == NULL)
        fail_msg("%s: %s", path, strerror(errno));
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    assert_string_equal(buf, text);
}

/* dir holds exactly these names (sorted, space-separated): nothing stray. */
static void assert_dir_holds(const char *dir, const char *names)
{
    struct dirent **list;
    int n = scandir(dir, &list, NULL, alphasort);
    assert_true(n >= 0);
    char got[512] = "";
    for (int i = 0; i < n; i++) {
        const char *e = list[i]->d_name;
        if (strcmp(e, ".") != 0 && strcmp(e, "..") != 0)
            snprintf(got + strlen(got), sizeof got - strlen(got), "%s%s", got[0] ? " " : "", e);
        free(list[i]);
    }
    free(list);
    assert_string_equal(got, names);
}

static void csv_renamed_when_whole(void **state)
{
    (void)state;
    char dir[] = "/tmp/hx-test-truth-csv-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char name[64], msg[HX_TRUTH_CSV_MSG_MAX];
    snprintf(name, sizeof name, "%s/t.csv", dir);
    assert_int_equal(hx_truth_csv_open(&csv, name, msg, sizeof msg), 0);
    assert_true(exists(csv.out.file));
    fputs("0,0.0\n", csv.out.f);
    assert_int_equal(hx_truth_csv_close(&csv, true, msg, sizeof msg), 0);
    assert_file_is(dir, "t.csv", CSV_HEADER "0,0.0\n");
    assert_dir_holds(dir, "t.csv");
    assert_int_equal(remove(name), 0);

    /* not kept: removed, and nothing in its place */
    assert_int_equal(hx_truth_csv_open(&csv, name, msg, sizeof msg), 0);
    assert_int_equal(hx_truth_csv_close(&csv, false, msg, sizeof msg), 0);
    assert_dir_holds(dir, "");
    assert_int_equal(hx_truth_csv_close(&csv, true, msg, sizeof msg), 0); /* not open */
    assert_int_equal(rmdir(dir), 0);
}

/* A directory made at the final name while the run went on: the rename
 * fails, and the data stays in the temporary beside it
 * (.t.csv.part-XXXXXX, hexa-sim --help), which the message names. */
static void csv_left_in_its_temporary_when_the_rename_fails(void **state)
{
    (void)state;
    char dir[] = "/tmp/hx-test-truth-csv-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char name[64], msg[HX_TRUTH_CSV_MSG_MAX] = "", part[HX_HOST_OUT_PATH_MAX];
    snprintf(name, sizeof name, "%s/t.csv", dir);
    assert_int_equal(hx_truth_csv_open(&csv, name, msg, sizeof msg), 0);
    fputs("0,0.0\n", csv.out.f);
    snprintf(part, sizeof part, "%s", csv.out.file);
    assert_int_equal(mkdir(name, 0700), 0);
    assert_int_equal(hx_truth_csv_close(&csv, true, msg, sizeof msg), -1);
    hx_assert_contains(msg, part);
    hx_assert_contains(msg, "left");
    const char *base = strrchr(part, '/') + 1;
    assert_int_equal(strncmp(base, ".t.csv.part-", 12), 0);
    assert_int_equal(strlen(base), 12 + 6);
    assert_file_is(dir, base, CSV_HEADER "0,0.0\n");
    assert_int_equal(remove(part), 0);
    assert_int_equal(rmdir(name), 0);
    assert_int_equal(rmdir(dir), 0);
}

/* What earlier runs left (an old CSV, an older hexa-sim's t.csv.part, a
 * temporary of a run killed by --die-after-ms) is theirs: a run that ends
 * before it starts, and one that ends well, leave it byte for byte. */
static void csv_leaves_what_other_runs_left(void **state)
{
    (void)state;
    char dir[] = "/tmp/hx-test-truth-csv-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char name[64], msg[HX_TRUTH_CSV_MSG_MAX];
    snprintf(name, sizeof name, "%s/t.csv", dir);
    put_file(dir, "t.csv", "old rows\n");
    put_file(dir, "t.csv.part", "an earlier run's rows\n");
    put_file(dir, ".t.csv.part-Ab12Cd", "a killed run's rows\n");
    const char *all = ".t.csv.part-Ab12Cd t.csv t.csv.part";
    assert_int_equal(hx_truth_csv_open(&csv, name, msg, sizeof msg), 0);
    assert_int_equal(hx_truth_csv_close(&csv, false, msg, sizeof msg), 0);
    assert_dir_holds(dir, all);
    assert_file_is(dir, "t.csv", "old rows\n");
    assert_file_is(dir, "t.csv.part", "an earlier run's rows\n");
    assert_file_is(dir, ".t.csv.part-Ab12Cd", "a killed run's rows\n");
    assert_int_equal(hx_truth_csv_open(&csv, name, msg, sizeof msg), 0);
    assert_int_equal(hx_truth_csv_close(&csv, true, msg, sizeof msg), 0);
    assert_dir_holds(dir, all);
    assert_file_is(dir, "t.csv", CSV_HEADER);
    assert_file_is(dir, "t.csv.part", "an earlier run's rows\n");
    assert_file_is(dir, ".t.csv.part-Ab12Cd", "a killed run's rows\n");
    char path[128];
    for (const char *p = all; *p != '\0';) {
        size_t n = strcspn(p, " ");
        snprintf(path, sizeof path, "%s/%.*s", dir, (int)n, p);
        assert_int_equal(remove(path), 0);
        p += n + (p[n] == ' ');
    }
    assert_int_equal(rmdir(dir), 0);
}

/* A link: the file it names gets the CSV, the link stays a link. */
static void csv_through_a_link_replaces_the_file_it_names(void **state)
{
    (void)state;
    char dir[] = "/tmp/hx-test-truth-csv-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char name[64], real[64], msg[HX_TRUTH_CSV_MSG_MAX], target[64];
    snprintf(name, sizeof name, "%s/t.csv", dir);
    snprintf(real, sizeof real, "%s/real.csv", dir);
    put_file(dir, "real.csv", "old rows\n");
    assert_int_equal(symlink("real.csv", name), 0);
    assert_int_equal(hx_truth_csv_open(&csv, name, msg, sizeof msg), 0);
    assert_int_equal(hx_truth_csv_close(&csv, true, msg, sizeof msg), 0);
    struct stat st;
    assert_int_equal(lstat(name, &st), 0);
    assert_true(S_ISLNK(st.st_mode));
    ssize_t n = readlink(name, target, sizeof target - 1);
    assert_int_equal(n, 8);
    target[n] = '\0';
    assert_string_equal(target, "real.csv");
    assert_file_is(dir, "real.csv", CSV_HEADER);
    assert_dir_holds(dir, "real.csv t.csv");
    assert_int_equal(remove(name), 0);
    assert_int_equal(remove(real), 0);
    assert_int_equal(rmdir(dir), 0);
}

/* Not a regular file (here a FIFO, as /dev/null is a device): written
 * directly, never replaced by a file renamed over it. */
static void csv_to_a_fifo_is_written_directly(void **state)
{
    (void)state;
    char dir[] = "/tmp/hx-test-truth-csv-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char name[64], msg[HX_TRUTH_CSV_MSG_MAX], buf[1024];
    snprintf(name, sizeof name, "%s/t.fifo", dir);
    assert_int_equal(mkfifo(name, 0600), 0);
    /* a reader first, so that the writer's open does not wait for one */
    int rfd = open(name, O_RDONLY | O_NONBLOCK);
    assert_true(rfd >= 0);
    assert_int_equal(hx_truth_csv_open(&csv, name, msg, sizeof msg), 0);
    assert_int_equal(hx_truth_csv_close(&csv, true, msg, sizeof msg), 0);
    ssize_t n = read(rfd, buf, sizeof buf - 1);
    close(rfd);
    assert_true(n >= 0);
    buf[n] = '\0';
    assert_string_equal(buf, CSV_HEADER);
    struct stat st;
    assert_int_equal(lstat(name, &st), 0);
    assert_true(S_ISFIFO(st.st_mode));
    assert_dir_holds(dir, "t.fifo");
    assert_int_equal(remove(name), 0);
    assert_int_equal(rmdir(dir), 0);
}

/* The writer publishes at least THREAD_SAMPLES samples, and goes on
 * (up to 100 times as many) until the reader has read MIN_CONCURRENT_READS
 * of them while it was writing: without overlap, no read could be torn and
 * the test would show nothing. */
#define THREAD_SAMPLES 200000u
#define MIN_CONCURRENT_READS 1000ul

typedef struct writer_arg {
    hx_truth_writer *w;
    unsigned long reads; /* the reader's count so far (atomic) */
    uint32_t last_step;  /* the last sample published, once done */
    int done;            /* atomic */
} writer_arg;

static void *writer_thread(void *p)
{
    writer_arg *a = p;
    uint32_t k = 0;
    do {
        k++;
        hx_truth_sample s = sample_k(k);
        hx_truth_publish(a->w, &s);
    } while (k < THREAD_SAMPLES ||
             (__atomic_load_n(&a->reads, __ATOMIC_ACQUIRE) < MIN_CONCURRENT_READS &&
              k < 100 * THREAD_SAMPLES)); /* a reader that never gets through fails, not hangs */
    a->last_step = k;
    __atomic_store_n(&a->done, 1, __ATOMIC_RELEASE);
    return NULL;
}

static void concurrent_reads_are_never_torn(void **state)
{
    (void)state;
    char name[64];
    unique_name(name, sizeof name, "mt");
    hx_truth_writer w;
    hx_truth_reader r;
    assert_int_equal(hx_truth_writer_open(&w, name), 0);
    assert_int_equal(hx_truth_reader_open(&r, name), 0);
    writer_arg a = {&w, 0, 0, 0};
    pthread_t t;
    assert_int_equal(pthread_create(&t, NULL, writer_thread, &a), 0);
    unsigned long reads = 0, torn = 0, backwards = 0;
    uint64_t last = 0;
    while (!__atomic_load_n(&a.done, __ATOMIC_ACQUIRE)) {
        hx_truth_sample got;
        int rc = hx_truth_read(&r, &got);
        if (rc == -ENODATA || rc == -EAGAIN)
            continue;
        assert_int_equal(rc, 0);
        reads++;
        __atomic_store_n(&a.reads, reads, __ATOMIC_RELEASE);
        torn += !consistent(&got);
        backwards += got.step < last;
        last = got.step;
    }
    pthread_join(t, NULL);
    hx_truth_sample got;
    assert_int_equal(hx_truth_read(&r, &got), 0);
    assert_true(got.step == a.last_step);
    assert_true(consistent(&got));
    print_message("%lu concurrent reads of %u samples\n", reads, (unsigned)a.last_step);
    assert_true(reads >= MIN_CONCURRENT_READS);
    assert_int_equal(torn, 0);
    assert_int_equal(backwards, 0);
    hx_truth_reader_close(&r);
    hx_truth_writer_close(&w);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(round_trip),
    cmocka_unit_test(odd_sequence_makes_the_reader_retry_then_give_up),
    cmocka_unit_test(foreign_objects_are_refused),
    cmocka_unit_test(a_failed_open_leaves_no_object),
    cmocka_unit_test(csv_renamed_when_whole),
    cmocka_unit_test(csv_left_in_its_temporary_when_the_rename_fails),
    cmocka_unit_test(csv_leaves_what_other_runs_left),
    cmocka_unit_test(csv_through_a_link_replaces_the_file_it_names),
    cmocka_unit_test(csv_to_a_fifo_is_written_directly),
    cmocka_unit_test(concurrent_reads_are_never_torn),
};

HX_TEST_MAIN("sim_truth", tests)
