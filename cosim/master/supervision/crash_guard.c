/* The crash guard of a run whose FMUs run in the master's own process (--isolate never):
 * at a fatal signal (an FMU's segfault, bus error, illegal instruction, arithmetic trap or
 * abort) the process becomes, by execve, the command the guard was given — a fresh
 * interpreter that reads what the run left in its file-backed post-mortem arena, finishes
 * the partial pair and says which FMU call crashed, with the run's exit code. The process
 * keeps its id (so its extracted FMUs and partial pair, named after it, are found), its
 * standard streams and its parent. Only async-signal-safe calls run in the handler: the
 * signal's number is written into the argument slot prepared for it, the signal mask is
 * cleared (execve would pass it on) and execve is called; if execve fails, the signal is
 * delivered as without the guard. */
#define _GNU_SOURCE
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

extern char **environ;

static const int SIGNALS[] = {SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGABRT};
#define N_SIGNALS (int)(sizeof SIGNALS / sizeof SIGNALS[0])

static char **g_argv;
static char *g_slot;                  /* "000": the signal's number is written here */
static struct sigaction g_old[N_SIGNALS];
static stack_t g_stack, g_old_stack;
static int g_on;

static void on_fatal(int sig) {
    sigset_t none;
    g_slot[0] = (char)('0' + sig / 100 % 10);
    g_slot[1] = (char)('0' + sig / 10 % 10);
    g_slot[2] = (char)('0' + sig % 10);
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, NULL);
    execve(g_argv[0], g_argv, environ);
    signal(sig, SIG_DFL);             /* no finisher: die by the signal */
    raise(sig);
}

/* argv (argc strings, copied): the finisher's command line; argv[slot] is replaced by the
 * signal's number (three digits). 0 on success. */
int guard_install(int argc, const char *const *argv, int slot) {
    if (g_on || argc < 1 || slot < 0 || slot >= argc) return 1;
    g_argv = calloc((size_t)argc + 1, sizeof *g_argv);
    if (!g_argv) return 1;
    for (int i = 0; i < argc; i++) {
        g_argv[i] = strdup(i == slot ? "000" : argv[i]);
        if (!g_argv[i]) return 1;
    }
    g_slot = g_argv[slot];
    /* the handler runs on a stack of its own in the installing thread (a stack overflow
     * there is a SIGSEGV too); in other threads on theirs */
    g_stack.ss_size = 1 << 16;
    g_stack.ss_sp = malloc(g_stack.ss_size);
    g_stack.ss_flags = 0;
    if (!g_stack.ss_sp || sigaltstack(&g_stack, &g_old_stack)) return 1;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_fatal;
    sa.sa_flags = SA_ONSTACK | SA_NODEFER | SA_RESETHAND;
    sigemptyset(&sa.sa_mask);
    for (int i = 0; i < N_SIGNALS; i++) sigaction(SIGNALS[i], &sa, &g_old[i]);
    g_on = 1;
    return 0;
}

/* the handlers there were before (e.g. Python's faulthandler) back; the copies freed */
void guard_remove(void) {
    if (!g_on) return;
    for (int i = 0; i < N_SIGNALS; i++) sigaction(SIGNALS[i], &g_old[i], NULL);
    sigaltstack(&g_old_stack, NULL);
    for (int i = 0; g_argv[i]; i++) free(g_argv[i]);
    free(g_argv);
    free(g_stack.ss_sp);
    g_argv = NULL;
    g_on = 0;
}
