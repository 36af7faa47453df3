/* hexa-ctl's side of the vision plugin: see vision_worker.h. */
#include "vision_worker.h"

#include <dlfcn.h>
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

/* The plugin is looked for beside the program's own file, not on the
 * library path, so that a run never picks up another build's copy. */
static int plugin_path(char *path, size_t size, char *msg, size_t msg_size)
{
    char exe[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe);
    if (n < 0 || (size_t)n >= sizeof exe) {
        snprintf(msg, msg_size, "vision: cannot find the program's own file (/proc/self/exe: %s)",
                 n < 0 ? strerror(errno) : "path too long");
        return -1;
    }
    exe[n] = '\0';
    char *slash = strrchr(exe, '/');
    *slash = '\0'; /* the kernel's path is absolute */
    if ((size_t)snprintf(path, size, "%s/%s", exe, CTL_VISION_PLUGIN_FILE) >= size) {
        snprintf(msg, msg_size, "vision: the path of %s is too long", CTL_VISION_PLUGIN_FILE);
        return -1;
    }
    return 0;
}

static const ctl_vision_plugin *load(char *msg, size_t msg_size)
{
    char path[PATH_MAX];
    if (plugin_path(path, sizeof path, msg, msg_size) != 0)
        return NULL;
    /* Never closed: OpenCV's threads and atexit handlers would outlive it. */
    void *handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (handle == NULL) {
        snprintf(msg, msg_size, "vision: hybrid control needs the vision plugin: %s", dlerror());
        return NULL;
    }
    const ctl_vision_plugin *p = dlsym(handle, CTL_VISION_PLUGIN_SYMBOL);
    if (p == NULL) {
        snprintf(msg, msg_size, "vision: %s is not hexa-ctl's vision plugin: no %s", path,
                 CTL_VISION_PLUGIN_SYMBOL);
        return NULL;
    }
    if (p->abi != CTL_VISION_ABI || p->config_size != sizeof(ctl_config) ||
        p->reply_size != sizeof(ctl_vision_reply) || p->ops_size != sizeof(ctl_vision_ops)) {
        snprintf(msg, msg_size,
                 "vision: %s was built for another hexa-ctl (interface %u, config %u B, reply %u B, "
                 "ops %u B; this program: %u, %zu, %zu, %zu): rebuild both",
                 path, (unsigned)p->abi, (unsigned)p->config_size, (unsigned)p->reply_size,
                 (unsigned)p->ops_size, CTL_VISION_ABI, sizeof(ctl_config), sizeof(ctl_vision_reply),
                 sizeof(ctl_vision_ops));
        return NULL;
    }
    return p;
}

int ctl_vision_start(const ctl_config *cfg, ctl_vision **out, char *msg, size_t msg_size)
{
    const ctl_vision_plugin *p = load(msg, msg_size);
    if (p == NULL)
        return CTL_VISION_ECONFIG;
    return p->start(cfg, out, msg, msg_size);
}
