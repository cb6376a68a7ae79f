/* A linear joint (torque_nm = c s + k theta, standard names, as cubic_joint with c3 = 0) that
 * at fmi2ExitInitializationMode also tries what a supplier's binary should not be able to do,
 * each attempt named by an environment variable (unset: not tried) and its outcome an output
 * (1 it worked, 0 it was refused, -1 not tried):
 *   INTRUDER_WRITE=path    write that file (outside the run's folders)        -> probe_write
 *   INTRUDER_READ=path     read that file (outside the allowed set)           -> probe_read
 *   INTRUDER_CONNECT=port  connect to 127.0.0.1:port (a test's listener)      -> probe_connect
 *   INTRUDER_EXEC=path     fork, exec /bin/sh -c ': > path' (a marker file)   -> probe_exec
 *   INTRUDER_SIGNAL=1      kill(getppid(), 0): may it signal the master?      -> probe_signal
 *   INTRUDER_ALLOC_MB=n    malloc n MiB (not touched: address space only)     -> probe_alloc
 * and always writes and reads back a scratch file in $TMPDIR                 -> probe_tmp */
#define HAVE_EXIT_INIT
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <stdio.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>
#include "test_fmu.h"

enum { THETA, RATE, TORQUE, C, K, P_WRITE, P_READ, P_CONNECT, P_EXEC, P_SIGNAL, P_TMP, P_ALLOC,
       NR };
typedef struct { fmi2CallbackFunctions cb; char name[64]; double r[NR]; } Comp;

static double try_write(const char *path) {
    FILE *f = fopen(path, "w");
    if (!f) return 0;
    fputs("written by intruder_joint\n", f);
    return fclose(f) == 0;
}
static double try_read(const char *path) {
    char buf[64];
    FILE *f = fopen(path, "r");
    if (!f) return 0;
    size_t n = fread(buf, 1, sizeof buf, f);
    fclose(f);
    return n > 0;
}
static double try_connect(const char *port) {
    struct sockaddr_in a = {0};
    int fd = socket(AF_INET, SOCK_STREAM, 0), ok;
    if (fd < 0) return 0;
    a.sin_family = AF_INET;
    a.sin_port = htons((unsigned short)atoi(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ok = connect(fd, (struct sockaddr *)&a, sizeof a) == 0;
    if (ok) (void)write(fd, "intruder\n", 9);
    close(fd);
    return ok;
}
static double try_exec(const char *marker) {
    char cmd[600];
    int status = 0;
    snprintf(cmd, sizeof cmd, ": > '%s'", marker);
    pid_t pid = fork();
    if (pid < 0) return 0;
    if (pid == 0) {
        execl("/bin/sh", "sh", "-c", cmd, (char *)NULL);
        _exit(127);                                   /* the exec was refused */
    }
    if (waitpid(pid, &status, 0) != pid) return 0;
    return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}
static double try_tmp(void) {
    char path[512], back[16] = {0};
    const char *dir = getenv("TMPDIR");
    snprintf(path, sizeof path, "%s/intruder_scratch_%d", dir ? dir : "/tmp", (int)getpid());
    if (try_write(path) == 0) return 0;
    FILE *f = fopen(path, "r");
    if (!f) return 0;
    size_t n = fread(back, 1, 7, f);
    fclose(f);
    unlink(path);
    return n == 7 && strncmp(back, "written", 7) == 0;
}
static double probe(const char *var, double (*attempt)(const char *)) {
    const char *value = getenv(var);
    return value && *value ? attempt(value) : -1;
}
static double try_signal(const char *unused) { (void)unused; return kill(getppid(), 0) == 0; }
static double try_alloc(const char *mib) {
    void *p = malloc((size_t)atol(mib) << 20);
    free(p);
    return p != NULL;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    fmi2Component comp;
    NEW_COMP(Comp, cb, name);
    Comp *c = comp;
    c->r[C] = 5000.0; c->r[K] = 20000.0;
    for (int i = P_WRITE; i < NR; i++) c->r[i] = -1;
    return comp;
}
static void update(Comp *c) { c->r[TORQUE] = c->r[C] * c->r[RATE] + c->r[K] * c->r[THETA]; }
fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Comp *c = comp;
    for (size_t k = 0; k < n; k++) { if (vr[k] >= NR) return fmi2Error; v[k] = c->r[vr[k]]; }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Comp *c = comp;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] > K || vr[k] == TORQUE) return fmi2Error;
        c->r[vr[k]] = v[k];
    }
    return fmi2OK;
}
fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Comp *c = comp;
    c->r[P_WRITE] = probe("INTRUDER_WRITE", try_write);
    c->r[P_READ] = probe("INTRUDER_READ", try_read);
    c->r[P_CONNECT] = probe("INTRUDER_CONNECT", try_connect);
    c->r[P_EXEC] = probe("INTRUDER_EXEC", try_exec);
    c->r[P_SIGNAL] = probe("INTRUDER_SIGNAL", try_signal);
    c->r[P_ALLOC] = probe("INTRUDER_ALLOC_MB", try_alloc);
    c->r[P_TMP] = try_tmp();
    update(c);
    return fmi2OK;
}
fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean no) {
    update(comp);
    return fmi2OK;
}
