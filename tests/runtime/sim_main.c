/*
** sim_main.c: a linked simulator as `spool run` builds one: main hands over to spool_main.
** SIM_MODEL names the model (spring_model by default), so one file serves every test model.
*/
#include "models.h"

#ifndef SIM_MODEL
#define SIM_MODEL spring_model
#endif

int main(int argc, char **argv)
{
    return spool_main(&SIM_MODEL, argc, argv);
}
