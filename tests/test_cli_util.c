/* test_cli_util.c - the tools' helpers: option parsing from one table,
 * output files (what is replaced and how, signals), sample layouts. */
#define _XOPEN_SOURCE 700 /* mknod, realpath */
#include "test_util.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/types.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli_util.h"
#include "sample_layout.h"

/* ---- a scratch directory ------------------------------------------------- */

static char dir[256];

static int make_dir(void **state)
{
    (void)state;
    return tu_scratch_make(dir, sizeof dir, "test_cli_util");
}

static int remove_dir(void **state)
{
    (void)state;
    return tu_scratch_remove(dir);
}

static const char *path_in(const char *name)
{
    static char p[4][320];
    static int k;
    k = (k + 1) % 4;
    snprintf(p[k], sizeof p[k], "%s/%s", dir, name);
    return p[k];
}

static void put_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fputs(text, f);
    assert_int_equal(fclose(f), 0);
}

static int file_is(const char *path, const char *text)
{
    char buf[256] = "";
    FILE *f = fopen(path, "rb");
    size_t n;
    if (!f)
        return 0;
    n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    return strcmp(buf, text) == 0;
}

/* Number of entries in the scratch directory that look like our temps. */
static int temp_files(void)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int n = 0;
    assert_non_null(d);
    while ((e = readdir(d)) != NULL)
        if (e->d_name[0] == '.' && strlen(e->d_name) > 8 &&
            strcmp(e->d_name, "..") != 0)
            n++;
    closedir(d);
    return n;
}

static int write_text(const char *path, const char *text, char *err)
{
    return cli_write_file_atomic(path, text, strlen(text), err, 512);
}

/* ---- output files --------------------------------------------------------- */

static void test_new_file_and_replace(void **state)
{
    char err[512];
    (void)state;
    assert_int_equal(write_text(path_in("a"), "one", err), 0);
    assert_true(file_is(path_in("a"), "one"));
    assert_int_equal(write_text(path_in("a"), "two", err), 0);
    assert_true(file_is(path_in("a"), "two"));
    assert_int_equal(temp_files(), 0);
}

static void test_mode_kept(void **state)
{
    char err[512];
    struct stat st;
    (void)state;
    put_file(path_in("m"), "old");
    assert_int_equal(chmod(path_in("m"), 0640), 0);
    assert_int_equal(write_text(path_in("m"), "new", err), 0);
    assert_int_equal(stat(path_in("m"), &st), 0);
    assert_int_equal(st.st_mode & 0777, 0640);
}

static void test_owner_kept_as_root(void **state)
{
    char err[512];
    struct stat st;
    (void)state;
    if (geteuid() != 0)
        skip();
    put_file(path_in("o"), "old");
    assert_int_equal(chown(path_in("o"), 1234, 5678), 0);
    assert_int_equal(write_text(path_in("o"), "new", err), 0);
    assert_int_equal(stat(path_in("o"), &st), 0);
    assert_int_equal(st.st_uid, 1234);
    assert_int_equal(st.st_gid, 5678);
}

static void test_symlink_written_through(void **state)
{
    char err[512];
    struct stat st;
    (void)state;
    put_file(path_in("target"), "old");
    assert_int_equal(symlink("target", path_in("link")), 0);
    assert_int_equal(write_text(path_in("link"), "new", err), 0);
    assert_int_equal(lstat(path_in("link"), &st), 0);
    assert_true(S_ISLNK(st.st_mode));
    assert_true(file_is(path_in("target"), "new"));
    /* a link to nothing is refused, and nothing is created */
    assert_int_equal(symlink("missing", path_in("dangling")), 0);
    assert_int_equal(write_text(path_in("dangling"), "x", err), -1);
    assert_non_null(strstr(err, "missing file"));
    assert_int_equal(access(path_in("missing"), F_OK), -1);
    assert_int_equal(temp_files(), 0);
}

static void test_hard_link_refused(void **state)
{
    char err[512];
    (void)state;
    put_file(path_in("h1"), "old");
    assert_int_equal(link(path_in("h1"), path_in("h2")), 0);
    assert_int_equal(write_text(path_in("h1"), "new", err), -1);
    assert_non_null(strstr(err, "hard links"));
    assert_true(file_is(path_in("h1"), "old"));
    assert_true(file_is(path_in("h2"), "old"));
}

/* Character devices and FIFOs are written into, never replaced. */
static void test_fifo_written_into(void **state)
{
    char err[512], buf[16] = "";
    struct stat st;
    int rfd;
    (void)state;
    assert_int_equal(mkfifo(path_in("fifo"), 0600), 0);
    /* a reader first (non-blocking), so that the writer's open returns */
    rfd = open(path_in("fifo"), O_RDONLY | O_NONBLOCK);
    assert_true(rfd >= 0);
    assert_int_equal(write_text(path_in("fifo"), "bytes", err), 0);
    assert_int_equal(read(rfd, buf, sizeof buf - 1), 5);
    assert_string_equal(buf, "bytes");
    close(rfd);
    assert_int_equal(lstat(path_in("fifo"), &st), 0);
    assert_true(S_ISFIFO(st.st_mode));
    assert_int_equal(st.st_mode & 0777, 0600);
    assert_int_equal(temp_files(), 0);
}

static void test_devices_written_into(void **state)
{
    char err[512];
    struct stat before, st;
    (void)state;
    assert_int_equal(stat("/dev/null", &before), 0);
    assert_int_equal(write_text("/dev/null", "x", err), 0);
    assert_int_equal(stat("/dev/null", &st), 0);
    assert_true(S_ISCHR(st.st_mode));
    assert_int_equal(st.st_mode, before.st_mode);
    assert_int_equal(st.st_rdev, before.st_rdev);
    /* through a symbolic link, which stays one */
    assert_int_equal(symlink("/dev/null", path_in("nulllink")), 0);
    assert_int_equal(write_text(path_in("nulllink"), "x", err), 0);
    assert_int_equal(lstat(path_in("nulllink"), &st), 0);
    assert_true(S_ISLNK(st.st_mode));
    if (access("/dev/full", W_OK) == 0) {
        assert_int_equal(write_text("/dev/full", "x", err), -1);
        assert_non_null(strstr(err, "cannot write /dev/full: No space left"));
    }
    /* a device node of our own (root only): its mode is not changed */
    if (mknod(path_in("null"), S_IFCHR | 0600, makedev(1, 3)) == 0) {
        assert_int_equal(write_text(path_in("null"), "x", err), 0);
        assert_int_equal(lstat(path_in("null"), &st), 0);
        assert_true(S_ISCHR(st.st_mode));
        assert_int_equal(st.st_mode & 0777, 0600);
    }
    assert_int_equal(temp_files(), 0);
}

static void test_special_files_refused(void **state)
{
    char err[512];
    struct stat st;
    (void)state;
    assert_int_equal(mkdir(path_in("d"), 0700), 0);
    assert_int_equal(write_text(path_in("d"), "x", err), -1);
    assert_non_null(strstr(err, "directory"));
    assert_int_equal(symlink("d", path_in("dlink")), 0);
    assert_int_equal(write_text(path_in("dlink"), "x", err), -1);
    if (mknod(path_in("blk"), S_IFBLK | 0600, makedev(7, 0)) == 0) {
        assert_int_equal(write_text(path_in("blk"), "x", err), -1);
        assert_non_null(strstr(err, "block device"));
        assert_int_equal(lstat(path_in("blk"), &st), 0);
        assert_true(S_ISBLK(st.st_mode));
    }
    assert_int_equal(temp_files(), 0);
}

static void test_input_refused(void **state)
{
    char err[512];
    uint8_t *data;
    size_t size;
    (void)state;
    put_file(path_in("in"), "input");
    assert_int_equal(symlink("in", path_in("alias")), 0);
    assert_int_equal(cli_read_file(path_in("in"), SIZE_MAX, &data, &size, err,
                                   sizeof err), 0);
    free(data);
    assert_int_equal(write_text(path_in("in"), "x", err), -1);
    assert_non_null(strstr(err, "input"));
    assert_int_equal(write_text(path_in("alias"), "x", err), -1);
    assert_int_equal(cli_check_output(path_in("in"), err, sizeof err), -1);
    assert_true(file_is(path_in("in"), "input"));
}

/* A signal while the temporary file exists removes it, and the signal still
 * ends the process. */
static void check_signal_cleanup(int sig)
{
    int pfd[2], status;
    pid_t pid;
    char c;
    assert_int_equal(pipe(pfd), 0);
    pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        cli_outfile o;
        char err[512];
        close(pfd[0]);
        if (cli_out_open(&o, path_in("sig"), err, sizeof err) != 0)
            _exit(3);
        if (write(pfd[1], "x", 1) != 1)
            _exit(4);
        for (;;)
            pause();
    }
    close(pfd[1]);
    assert_int_equal(read(pfd[0], &c, 1), 1);
    close(pfd[0]);
    assert_int_equal(temp_files(), 1);
    assert_int_equal(kill(pid, sig), 0);
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFSIGNALED(status));
    assert_int_equal(WTERMSIG(status), sig);
    assert_int_equal(temp_files(), 0);
    assert_int_equal(access(path_in("sig"), F_OK), -1);
}

static void test_signal_removes_temp(void **state)
{
    (void)state;
    check_signal_cleanup(SIGTERM);
    check_signal_cleanup(SIGINT);
}

/* ---- option parsing -------------------------------------------------------- */

static const cli_option opts[] = {
    {"output", 'o', "FILE", "write FILE"},
    {"flag", 'f', NULL, "a flag\nwith two lines"},
    {"count", 0, "N", "a number"},
};

typedef struct seen {
    char log[256];
} seen;

static int record(void *user, int opt, const char *val)
{
    seen *s = user;
    size_t n = strlen(s->log);
    snprintf(s->log + n, sizeof s->log - n, "%d=%s;", opt, val ? val : "-");
    return opt == 2 && val && strcmp(val, "stop") == 0 ? 42 : 0;
}

static int parse(seen *s, int argc, char **argv)
{
    memset(s, 0, sizeof *s);
    return cli_parse_args(argc, argv, "t", opts, 3, record, s);
}

static void test_parse_args(void **state)
{
    seen s;
    char *a1[] = {"t", "in", "-o", "out", "--flag", "-", "--count=3", "--",
                  "-f", NULL};
    char *a2[] = {"t", "-oX", "-f", "--output", "Y", NULL};
    char *a3[] = {"t", "--count", "stop", "more", NULL};
    (void)state;
    assert_int_equal(parse(&s, 9, a1), 0);
    assert_string_equal(s.log, "-1=in;0=out;1=-;-1=-;2=3;-1=-f;");
    assert_int_equal(parse(&s, 5, a2), 0);
    assert_string_equal(s.log, "0=X;1=-;0=Y;");
    assert_int_equal(parse(&s, 4, a3), 42); /* the callback's status */
    assert_string_equal(s.log, "2=stop;");
}

static void test_parse_errors(void **state)
{
    seen s;
    char *bad[][3] = {{"t", "--bogus", NULL}, {"t", "-x", NULL},
                      {"t", "--flag=1", NULL}, {"t", "--count", NULL},
                      {"t", "-o", NULL}};
    size_t i;
    (void)state;
    for (i = 0; i < sizeof bad / sizeof bad[0]; i++)
        assert_int_equal(parse(&s, 2, bad[i]), 1);
}

static void test_help_lists_every_option(void **state)
{
    char buf[2048] = "";
    FILE *f = fmemopen(buf, sizeof buf - 1, "w");
    (void)state;
    assert_non_null(f);
    cli_print_options(f, opts, 3);
    fclose(f);
    assert_non_null(strstr(buf, "  -o, --output FILE   write FILE\n"));
    assert_non_null(strstr(buf, "  -f, --flag          a flag\n"
                                "                      with two lines\n"));
    assert_non_null(strstr(buf, "      --count N       a number\n"));
}

/* ---- sample layouts ----------------------------------------------------------- */

static srsw_image gray8(uint8_t *px, uint32_t n)
{
    srsw_image im = {n, 1, 1, 8, n, px};
    return im;
}

static void test_reduce_only_when_exact(void **state)
{
    uint8_t padded[3] = {0x00, 0x10, 0x20}, rep[3] = {0x00, 0x11, 0xff};
    uint8_t neither[3] = {0x00, 0x13, 0x20};
    srsw_image f = gray8(padded, 3), c, back;
    io_layout l;
    (void)state;
    assert_int_equal(io_layout_reduce(&f, 4, &c, &l), 1);
    assert_int_equal(l.mode, IO_LAYOUT_PADDED);
    assert_int_equal(c.bit_depth, 4);
    assert_int_equal(io_layout_restore(&l, &c, &back), 0);
    assert_memory_equal(back.pixels, padded, 3);
    free(back.pixels);
    free(c.pixels);
    f = gray8(rep, 3);
    assert_int_equal(io_layout_reduce(&f, 4, &c, &l), 1);
    assert_int_equal(l.mode, IO_LAYOUT_REPLICATED);
    assert_int_equal(((uint8_t *)c.pixels)[1], 1);
    free(c.pixels);
    f = gray8(neither, 3);
    assert_int_equal(io_layout_reduce(&f, 4, &c, &l), 0);
}

static void test_layout_text(void **state)
{
    static const char *texts[] = {"stored 8 maxval 200", "stored 16 sbit 12",
                                  "replicated 5 in 16", "zero-padded 4 in 8",
                                  "stored 4"};
    static const char *bad[] = {"stored 8 maxval 256", "replicated 8 in 8",
                                "zero-padded 4", "stored", "stored 17",
                                "padded 4 in 8", "stored 8 sbit 8 x"};
    char buf[96];
    io_layout l;
    size_t i;
    (void)state;
    for (i = 0; i < sizeof texts / sizeof texts[0]; i++) {
        assert_int_equal(io_layout_parse(texts[i], strlen(texts[i]), &l), 0);
        assert_int_equal(io_layout_format(&l, buf, sizeof buf), 0);
        assert_string_equal(buf, texts[i]);
    }
    for (i = 0; i < sizeof bad / sizeof bad[0]; i++)
        assert_int_equal(io_layout_parse(bad[i], strlen(bad[i]), &l), -1);
}

static void test_bounds_in_file_units(void **state)
{
    io_layout l;
    (void)state;
    assert_int_equal(io_layout_parse("zero-padded 4 in 8", 18, &l), 0);
    assert_int_equal(io_layout_file_error(&l, 1), 16);
    assert_int_equal(io_layout_coded_bound(&l, 17), 1);
    assert_int_equal(io_layout_coded_bound(&l, 15), 0);
    assert_int_equal(io_layout_parse("replicated 4 in 8", 17, &l), 0);
    assert_int_equal(io_layout_file_error(&l, 1), 17);
    assert_int_equal(io_layout_coded_bound(&l, 16), 0);
    assert_int_equal(io_layout_coded_bound(&l, 34), 2);
    assert_int_equal(io_layout_parse("replicated 5 in 8", 17, &l), 0);
    /* 5 in 8: steps of 8 or 9 (v << 3 | v >> 2) */
    assert_int_equal(io_layout_file_error(&l, 1), 9);
    assert_int_equal(io_layout_coded_bound(&l, 8), 0);
    assert_int_equal(io_layout_parse("stored 8 maxval 200", 19, &l), 0);
    assert_int_equal(io_layout_coded_bound(&l, 3), 3);
}

int main(void)
{
    tu_filter_from_env();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_new_file_and_replace),
        cmocka_unit_test(test_mode_kept),
        cmocka_unit_test(test_owner_kept_as_root),
        cmocka_unit_test(test_symlink_written_through),
        cmocka_unit_test(test_hard_link_refused),
        cmocka_unit_test(test_fifo_written_into),
        cmocka_unit_test(test_devices_written_into),
        cmocka_unit_test(test_special_files_refused),
        cmocka_unit_test(test_input_refused),
        cmocka_unit_test(test_signal_removes_temp),
        cmocka_unit_test(test_parse_args),
        cmocka_unit_test(test_parse_errors),
        cmocka_unit_test(test_help_lists_every_option),
        cmocka_unit_test(test_reduce_only_when_exact),
        cmocka_unit_test(test_layout_text),
        cmocka_unit_test(test_bounds_in_file_units),
    };
    return cmocka_run_group_tests(tests, make_dir, remove_dir);
}
