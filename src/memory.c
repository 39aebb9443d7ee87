/* The block pool: first fit over gaps, merging of neighbours, compaction as the last resort. */
#include "memory.h"

#include "check.h"

#include <string.h>

typedef struct block_header {
    size_t size;    ///< bytes of the whole block, header included
    uint32_t owner;
    uint32_t live;
} block_header;

#define HEADER_BYTES memory_align(sizeof(block_header))

size_t drape_memory_block_cost(size_t payload_bytes) { return HEADER_BYTES + memory_align(payload_bytes); }

void drape_memory_pool_init(memory_pool* pool, void* base, size_t bytes, memory_relocate_fn* relocate, void* context)
{
    pool->base = (unsigned char*)base;
    pool->capacity = bytes & ~(size_t)(MEMORY_ALIGN - 1);
    pool->top = 0;
    pool->live_bytes = 0;
    pool->relocate = relocate;
    pool->relocate_context = context;
}

static block_header* block_at(const memory_pool* pool, size_t offset)
{
    return (block_header*)(void*)(pool->base + offset);
}

/* A block header that the walk over the pool may trust: inside the used part, whole. */
static int block_sane(const memory_pool* pool, size_t offset)
{
    const block_header* block = block_at(pool, offset);
    return offset % MEMORY_ALIGN == 0 && block->size >= HEADER_BYTES && block->size % MEMORY_ALIGN == 0 &&
           block->size <= pool->top - offset && (block->live == 0 || block->live == 1);
}

static void compact(memory_pool* pool)
{
    size_t read = 0, write = 0;
    while (read < pool->top) {
        DRAPE_ASSERT(block_sane(pool, read));
        block_header* block = block_at(pool, read);
        size_t size = block->size;
        if (block->live) {
            if (write != read) {
                memmove(pool->base + write, pool->base + read, size);
                block_header* moved = block_at(pool, write);
                pool->relocate(pool->relocate_context, moved->owner, pool->base + write + HEADER_BYTES);
            }
            write += size;
        }
        read += size;
    }
    pool->top = write;
}

static unsigned char* take(memory_pool* pool, size_t offset, size_t size, uint32_t owner)
{
    block_header* block = block_at(pool, offset);
    if (offset == pool->top) {
        pool->top += size;
        block->size = size;
    } else if (block->size - size >= HEADER_BYTES + MEMORY_ALIGN) {
        block_header* rest = block_at(pool, offset + size);
        rest->size = block->size - size;
        rest->owner = 0;
        rest->live = 0;
        block->size = size;
    }
    block->owner = owner;
    block->live = 1;
    pool->live_bytes += block->size;
    return pool->base + offset + HEADER_BYTES;
}

unsigned char* drape_memory_pool_alloc(memory_pool* pool, size_t payload_bytes, uint32_t owner)
{
    size_t size = drape_memory_block_cost(payload_bytes);
    if (size > pool->capacity - pool->live_bytes) return NULL;
    for (size_t offset = 0; offset < pool->top; offset += block_at(pool, offset)->size) {
        DRAPE_ASSERT(block_sane(pool, offset));
        block_header* block = block_at(pool, offset);
        if (!block->live && block->size >= size) return take(pool, offset, size, owner);
    }
    if (pool->capacity - pool->top < size) compact(pool);
    if (pool->capacity - pool->top < size) return NULL;
    return take(pool, pool->top, size, owner);
}

void drape_memory_pool_free(memory_pool* pool, unsigned char* payload)
{
    DRAPE_ASSERT(payload >= pool->base + HEADER_BYTES && payload <= pool->base + pool->top);
    block_header* block = (block_header*)(void*)(payload - HEADER_BYTES);
    DRAPE_ASSERT(block_sane(pool, (size_t)(payload - HEADER_BYTES - pool->base)) && block->live == 1);
    DRAPE_ASSERT(pool->live_bytes >= block->size);
    block->live = 0;
    pool->live_bytes -= block->size;
    /* Merge runs of free blocks and drop a free tail, so that an empty pool is one gap again. */
    size_t offset = 0, last_live_end = 0;
    while (offset < pool->top) {
        DRAPE_ASSERT(block_sane(pool, offset));
        block_header* current = block_at(pool, offset);
        if (!current->live) {
            size_t next = offset + current->size;
            while (next < pool->top && !block_at(pool, next)->live) {
                current->size += block_at(pool, next)->size;
                next = offset + current->size;
            }
        } else {
            last_live_end = offset + current->size;
        }
        offset += current->size;
    }
    pool->top = last_live_end;
}
